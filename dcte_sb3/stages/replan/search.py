"""The exhaustive search of an area's joint states, and what it steers in a training: the lowest cost it
may stop at, its initial exploration and its patience (the ``joint_search_feasibility``,
``stop_at_search_optimum``, ``exploration_from_search`` and ``patience_from_search`` assists).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.search.joint_states import (
    SearchLimitReached,
    fewest_steps_to_success,
    lowest_sum_of_costs,
)
from dcte_sb3.stages.replan.settings import JointReplanSettings


def search_area(
    env: JointActionGridEnv,
    record: dict[str, Any],
    lower_bound: int,
    rested: tuple[int, ...] = (),
    deadline: Deadline | None = None,
) -> int | None:
    """The lowest sum of costs of a joint plan in ``env``, by exhaustive search, or ``None`` when
    it has none; ``lower_bound`` when the search is too large to decide. What it found goes into
    ``record``: ``fewest_steps`` and ``lowest_cost`` (``null`` for no plan), or ``search``; with
    robots that have ``rested`` on their goals, also ``resting_robots_stay``: whether a plan that
    keeps them all on their goals is as cheap as any."""
    started = time.perf_counter()
    try:
        record["fewest_steps"] = fewest_steps_to_success(env, deadline=deadline)
        if record["fewest_steps"] is None:
            record["lowest_cost"] = None
        else:
            record["lowest_cost"] = lowest_sum_of_costs(env, rested=rested, deadline=deadline)
        if record["lowest_cost"] is not None and any(rested):
            # a rest larger than any plan's cost: a plan pays it only if no plan keeps them
            never = env.max_episode_steps * env.n_robots + 1
            staying = lowest_sum_of_costs(env, rested=[never if r else 0 for r in rested], deadline=deadline)
            record["resting_robots_stay"] = staying == record["lowest_cost"]
    except SearchLimitReached as limit:
        if "lowest_cost" in record:
            record["search"] = f"whether the resting robots can stay undecided: {limit}"
            return record["lowest_cost"]
        record["search"] = f"undecided: {limit}"
        return lower_bound
    finally:
        record["search_time_s"] = round(time.perf_counter() - started, 4)
    return record["lowest_cost"]


def searched_plan(
    make_env: Callable[[], JointActionGridEnv], rested: Sequence[int] = (), deadline: Deadline | None = None
) -> tuple[JointActionGridEnv, int, int] | None:
    """The env of ``make_env``, its fewest joint steps and lowest sum of costs by the search, or
    ``None`` when it has no plan, no env can be made, or the search is too large to decide."""
    try:
        env = make_env()
        fewest = fewest_steps_to_success(env, deadline=deadline)
        lowest = None if fewest is None else lowest_sum_of_costs(env, rested=rested, deadline=deadline)
    except (ValueError, SearchLimitReached):
        return None
    return None if lowest is None else (env, fewest, int(lowest))


def exploration_from_search(
    settings: JointReplanSettings, agent: Any, fewest_steps: int | None, record: dict[str, Any]
) -> float | None:
    """An attempt's initial exploration rate from its area's fewest joint steps
    (``initial_exploration_per_step``), at most the agent's, as recorded; ``None``: the agent's."""
    if settings.initial_exploration_per_step is None or not fewest_steps or "leave_goal_rewards" in record:
        return None
    eps = min(float(agent.model.exploration_initial_eps), settings.initial_exploration_per_step * fewest_steps)
    record["exploration_initial_eps"] = round(eps, 4)
    return eps


def patience_from_search(settings: JointReplanSettings, patience: int | None, record: dict[str, Any]) -> int | None:
    """An attempt's early-stopping patience where the search found the area's lowest cost (a plan
    that cheap stops the training at once): ``patience_above_lowest`` if longer than the agent's
    ``patience``; ``None`` where it does not apply (the agent's)."""
    if patience is None or settings.patience_above_lowest is None or record.get("lowest_cost") is None:
        return None
    return max(int(patience), int(settings.patience_above_lowest))
