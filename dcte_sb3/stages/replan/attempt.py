"""One stage-3 attempt from its area to its outcome: the area search and the parts it gates
(:func:`prepare`), the attempt's training (:func:`training_of`) and what it came to
(:func:`finish`). The loop over attempts and its state are :mod:`~dcte_sb3.stages.replan.loop`'s.
"""

from __future__ import annotations

import functools
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.plans.plan import CollisionArea
from dcte_sb3.rl.agent import model_factory
from dcte_sb3.rl.training import TrainingResult
from dcte_sb3.runtime.ahead import PRESUMED
from dcte_sb3.stages.individual import robot_seed
from dcte_sb3.stages.replan.area import Replan, pairs, window_segments
from dcte_sb3.stages.replan.parts.alone import AloneArea, alone_first, robot_alone
from dcte_sb3.stages.replan.parts.blocker import unconfirm
from dcte_sb3.stages.replan.parts.idle_partners import hold_idle_partners
from dcte_sb3.stages.replan.parts.reroute import reroute_group
from dcte_sb3.stages.replan.parts.resolver import resolve_first
from dcte_sb3.stages.replan.parts.rests import rest_rewards
from dcte_sb3.stages.replan.plan_check import judged
from dcte_sb3.stages.replan.search import exploration_from_search, patience_from_search, search_area
from dcte_sb3.stages.replan.training import (
    Training,
    discard_later_attempts,
    record_training_assists,
    with_attempt,
)

if TYPE_CHECKING:  # the loop's state, which imports this module
    from dcte_sb3.stages.replan.loop import GroupReplanning


#: what a part gives back for an area it leaves untrained
SKIP = object()


@dataclass
class Attempt:
    """One attempt: its area and record, and what the search and its parts made of the area."""

    index: int
    area: CollisionArea
    record: dict[str, Any]
    rested: tuple[int, ...]
    area_env: functools.partial
    unconfirmed: tuple[int, ...]
    #: the robot that trains alone (the schedule's split, or ``alone_first``)
    alone: AloneArea | None = None
    first_alone: bool = False
    probe: JointActionGridEnv | None = None
    lowest_cost: int | None = None


#: a part's hook before an attempt trains: ``SKIP`` (the area is left untrained), a
#: :class:`Replan` (the group's replanning ends with it), or ``None`` (on to the next hook)
BeforeTraining = Callable[["GroupReplanning", Attempt], "Replan | object | None"]


def _robot_alone(group: GroupReplanning, attempt: Attempt) -> object | None:
    """Once the group has split: the robot alone, searched instead of the group (the joint
    search said its piece before); ``SKIP`` if no robot has a plan alone in the area."""
    with group.assists.timed("robot_alone_by_search"):
        attempt.alone = robot_alone(group, attempt)
    if attempt.alone is None:
        return group.skip_area(
            attempt, "no robot of the group has a plan alone in this area (exhaustive search): not trained"
        )
    return None


def _alone_first(group: GroupReplanning, attempt: Attempt) -> None:
    alone_first(group, attempt)
    attempt.first_alone = attempt.alone is not None


def before_training(group: GroupReplanning) -> tuple[BeforeTraining, ...]:
    """The hooks an attempt passes before it trains, in order: the area's joint env and search
    (with the blocking robot), the ways round resting robots, and one robot alone first; once
    the group has split, its robot alone instead. The pretrained resolver (``resolver``) comes
    after the area's env, before anything else. Each part decides for itself, from the
    settings and the group's state, whether it has anything to do."""
    if group.splitting:
        return (_robot_alone,)
    return (_search_jointly, resolve_first, reroute_group, _alone_first)


def prepare(group: GroupReplanning, attempt: Attempt) -> Replan | object | None:
    """The hooks before the attempt trains (:func:`before_training`): ``SKIP`` for an area left
    untrained, a :class:`Replan` where the group was rerouted, else ``None``."""
    for hook in before_training(group):
        outcome = hook(group, attempt)
        if outcome is not None:
            return outcome
    return None


def _search_jointly(group: GroupReplanning, attempt: Attempt) -> object | None:
    """The area's joint env and, with ``search_areas``, its exhaustive search: the lowest cost
    a training may stop at, an area with no joint plan skipped, and on the first area a robot
    left out where its path blocks (``blocker_above_steps``). ``SKIP`` or ``None``."""
    settings, record = group.settings, attempt.record
    try:
        attempt.probe = attempt.area_env(
            group.options, settings.confirmed_paths_as, settings.safety_margin, attempt.unconfirmed
        )
    except ValueError as error:
        return group.skip_area(attempt, f"no joint env: {error}")
    # no joint plan costs less than the sum of the robots' own shortest paths
    attempt.lowest_cost = int(attempt.probe.shortest_distances.sum())
    if not settings.search_areas:
        return None
    with group.assists.timed("joint_search_feasibility"):
        attempt.lowest_cost = search_area(
            attempt.probe, record, attempt.lowest_cost, attempt.rested, group.context.deadline
        )
    # a search too large to decide has no fewest_steps, and seeks no blocker
    fewest = record.get("fewest_steps", 0)
    if group.seek_blocker_first and group.area_index == 0 and (fewest is None or fewest > settings.blocker_above_steps):
        group.seek_blocker_first = False
        blocker = group.blocking_robot(attempt.area)
        group.first_area_blocker, group.first_area_searched = blocker, True
        if blocker is not None and blocker[1] <= settings.blocker_above_steps:
            group.blocker_sought = True
            # on the first area, before anything trained: the schedule stands where it is
            group.partners = unconfirm(group.details, group.partners, blocker[0])
            record["result"] = f"not trained: robot {blocker[0] + 1} left out of the confirmed paths"
            return SKIP
    if attempt.lowest_cost is None:
        return group.skip_area(attempt, "no joint plan in this area (exhaustive search): not trained")
    return None


def training_of(group: GroupReplanning, attempt: Attempt) -> Training:
    """The attempt's training: its env (the robot alone's, or the group's with its idle partners
    held and its rest rewards), its model (the retry model after a training that learned
    nothing), its exploration and patience from the search, its seed and its stop rules."""
    settings, record, context = group.settings, attempt.record, group.context
    retrying = bool((group.retried or group.retried_env) and group.trainings)
    fewest_steps = record.get("fewest_steps")
    if attempt.alone is not None:
        alone = attempt.alone
        record["alone"] = alone.record
        attempt.area, attempt.probe, attempt.lowest_cost, attempt.rested = (
            alone.area,
            alone.env,
            alone.lowest_cost,
            alone.rested,
        )
        fewest_steps = alone.record["fewest_steps"]
        make_env = alone.make_env
    else:
        make_env = _group_env(group, attempt, fewest_steps, retrying)
    attempt_agent = group.agent
    if retrying:
        attempt_agent = group.retry_agent
        if group.retried:
            record["retry_model"] = group.retried
    make_model = model_factory(attempt_agent)
    eps = exploration_from_search(settings, attempt_agent, fewest_steps, record)
    if eps is not None:
        make_model = functools.partial(make_model, exploration_initial_eps=eps)
        group.assists.use("exploration_from_search")
    patience = patience_from_search(settings, attempt_agent.early_stopping.patience, record)
    if patience is None:
        patience = attempt_agent.early_stopping.patience
    else:
        group.assists.use("patience_from_search")
    area, name = attempt.area, group.round_name
    return Training(
        make_env=make_env,
        make_model=make_model,
        agent=attempt_agent,
        area=area,
        name=f"{name}_robots{'-'.join(str(r + 1) for r in area.robots)}_attempt{attempt.index + 1}",
        # its own seed per round, cluster and attempt: a retry is a new draw
        seed=robot_seed(context.seed, zlib.crc32(f"{name}/{min(group.cluster)}/{attempt.index}".encode())),
        patience=patience,
        lowest_cost=attempt.lowest_cost if settings.stop_at_known_cost else None,
        give_up_after=None if settings.give_up_steps is None else int(settings.give_up_steps) * pairs(area),
        refine=functools.partial(judged, attempt.probe, attempt.rested, settings.drop_needless_waits),
    )


def _group_env(group: GroupReplanning, attempt: Attempt, fewest_steps: int | None, retrying: bool) -> functools.partial:
    """The group's joint env for the attempt: its idle partners held to their paths where the
    search allows (``confirm_idle_partners``), its rest rewards, and the retry env's options."""
    settings, record = group.settings, attempt.record
    held_started = time.perf_counter()
    held = hold_idle_partners(
        attempt.area_env, group.window_rules, group.idle, attempt.rested, fewest_steps, group.context.deadline
    )
    if group.idle and fewest_steps is not None:
        group.assists.use("idle_partners_by_search", time.perf_counter() - held_started)
    if held is not None:
        attempt.probe, attempt.unconfirmed, attempt.lowest_cost = held.env, held.unconfirmed, held.lowest_cost
        record |= held.record | {"confirmed_partners": [robot + 1 for robot in group.idle]}
    area_options = group.options | rest_rewards(settings, attempt.rested, record, group.leave_reward_learned_nothing)
    if retrying and group.retried_env:
        area_options = area_options | group.retried_env
        record["retry_env"] = group.retried_env
    return functools.partial(
        attempt.area_env, area_options, settings.confirmed_paths_as, settings.safety_margin, attempt.unconfirmed
    )


def finish(
    group: GroupReplanning, attempt: Attempt, training: Training, result: TrainingResult, fork: Any
) -> Replan | None:
    """What the attempt's training came to: the group's plan if it learned one, else ``None``
    for the next attempt (or, where a fork went on ahead, the fork's outcome)."""
    record, context = attempt.record, group.context
    if fork is PRESUMED:
        # this process is the fork: on as if the attempt had learned no plan
        group.details.setdefault("trained_ahead", []).append(attempt.index + 1)
        fork = None
    searched = record.get("lowest_cost") is not None or attempt.alone is not None
    record_training_assists(group.assists, result, searched=searched)
    group.env_steps += result.env_steps
    group.trainings += not attempt.first_alone
    group.alone_trainings += group.splitting
    record |= {"env_steps": result.env_steps, "wall_time_s": round(result.wall_time_s, 3)}
    if result.best is None:
        group.leave_reward_learned_nothing |= "leave_goal_rewards" in record
        record["result"] = (
            f"gave up after {result.env_steps} steps without a solved rollout"
            if result.gave_up
            else "no collision-free joint plan learned"
        )
        # what follows this attempt is the fork's to tell: it went on ahead
        outcome = None if fork is None else fork.outcome()
        return None if outcome is None else with_attempt(outcome, attempt.index, record, result.env_steps)
    if fork is not None:
        ran_s = fork.cancel()
        details = group.details
        details["trained_ahead_cancelled_s"] = round(details.get("trained_ahead_cancelled_s", 0.0) + ran_s, 3)
        discard_later_attempts(context, group.round_name, group.cluster, attempt.index)
    record["result"] = f"solved in {result.best.steps} local steps"
    record["cost"] = result.best.cost
    group.details["solved_by"] = "trained"
    record["first_success_step"] = result.first_success_step
    area = training.area
    segments = window_segments(area, result.best, wait_to_ends=group.settings.waits_on_exits)
    return Replan(area, segments, group.report(True))
