"""One robot of the group trains alone, the others held to their paths: after the joint attempts
(``alone_attempts``) or first (``alone_first``; the ``robot_alone_by_search`` assist).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.stages.replan.area import WindowRules, segment_cost

if TYPE_CHECKING:  # the loop's state, which imports this part
    from dcte_sb3.stages.replan.attempt import Attempt
    from dcte_sb3.stages.replan.loop import GroupReplanning
from dcte_sb3.stages.replan.search import searched_plan


@dataclass(frozen=True)
class AloneArea:
    """One robot of a group's area replanning alone, the group's others held to their paths."""

    area: CollisionArea
    env: JointActionGridEnv
    make_env: functools.partial
    lowest_cost: int
    rested: tuple[int, ...]
    record: dict[str, Any]


def alone_in_area(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    rules: WindowRules,
    rested: tuple[int, ...],
    deadline: Deadline | None = None,
) -> AloneArea | None:
    """The robot of ``area`` that replans alone most cheaply: its own env in the area (5 actions)
    with the group's other robots held to their current paths like confirmed ones, chosen by the
    search's lowest sum of costs of the window (its plan, the others' segments as they are);
    ``None`` when no robot of the group has a plan alone. A robot that stays on its goal after
    the window must find it free of the held paths for good (``final_goals``): else holding a
    robot that passes its goal later would seem solved at once."""
    best: tuple[tuple[int, int], AloneArea] | None = None
    for k, robot in enumerate(area.robots):
        single = replace(area, robots=(robot,), ends=(area.robot_ends[k],) if area.ends else ())
        final = area.robot_ends[k] >= len(plan.paths[robot]) - 1
        alone_rules = replace(rules, options=rules.options | {"final_goals": [final]})
        make_env = functools.partial(alone_rules.env, problem, plan, single)
        searched = searched_plan(make_env, (rested[k],), deadline)
        if searched is None:
            continue
        env, fewest, lowest = searched
        held_cost = sum(
            segment_cost(plan, other, area.t_start, end, rest)
            for other, end, rest in zip(area.robots, area.robot_ends, rested)
            if other != robot
        )
        record = {
            "robot": robot + 1,
            "fewest_steps": fewest,
            "lowest_cost": int(lowest),
            "window_cost": lowest + held_cost,
        }
        key = (lowest + held_cost, fewest)
        if best is None or key < best[0]:
            best = key, AloneArea(single, env, make_env, int(lowest), (rested[k],), record)
    return None if best is None else best[1]


def robot_alone(group: GroupReplanning, attempt: Attempt) -> AloneArea | None:
    return alone_in_area(
        group.problem, group.plan, attempt.area, group.window_rules, attempt.rested, group.context.deadline
    )


def alone_first(group: GroupReplanning, attempt: Attempt) -> None:
    """``alone_first``, once: one robot alone trains first where the search finds its plan as
    cheap as the group's cheapest, in at most ``alone_first_max_steps`` steps."""
    settings, record = group.settings, attempt.record
    if not settings.alone_first or group.alone_first_tried or record.get("lowest_cost") is None:
        return
    group.alone_first_tried = True
    with group.assists.timed("robot_alone_by_search"):
        candidate = robot_alone(group, attempt)
    if (
        candidate is not None
        and candidate.record["window_cost"] <= record["lowest_cost"]
        and (
            settings.alone_first_max_steps is None or candidate.record["fewest_steps"] <= settings.alone_first_max_steps
        )
    ):
        attempt.alone = candidate
