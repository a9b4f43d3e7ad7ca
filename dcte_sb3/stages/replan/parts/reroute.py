"""Ways round the robots resting on their goals, trained on the whole map before the area
(``reroute_around_rest``; the ``reroute_gated_by_search`` assist).
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import CollisionArea, Path, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.individual import learn_one_path, robot_seed
from dcte_sb3.stages.replan.area import STAGE, Replan, conflict_partners, window_extra
from dcte_sb3.world.grid import UNREACHABLE, Cell, distance_map

if TYPE_CHECKING:  # the loop's state, which imports this part
    from dcte_sb3.stages.replan.attempt import Attempt
    from dcte_sb3.stages.replan.loop import GroupReplanning


@dataclass(frozen=True)
class _Rerouted:
    """What :func:`reroute_passers` found: the new paths as a replan (``None``: keep to the
    area), the env steps it trained, and its attempt record."""

    replan: Replan | None
    env_steps: int
    record: dict[str, Any]


@dataclass(frozen=True)
class RerouteLimits:
    """How many more robots the ways round may meet: ``more_partners`` beyond those the
    passers' current paths meet (``None``: any), plus one for every ``steps_per_partner`` steps
    they save against the area's plan (``None``: none)."""

    more_partners: int | None = None
    steps_per_partner: int | None = None

    def allowed(self, steps_saved: int) -> int | None:
        if self.more_partners is None:
            return None
        return self.more_partners + (0 if self.steps_per_partner is None else steps_saved // self.steps_per_partner)


def reroute_passers(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    rested: Sequence[int],
    window_extra_steps: int,
    context: RunContext,
    round_name: str,
    limits: RerouteLimits = RerouteLimits(),
) -> _Rerouted:
    """Each robot of ``area`` that has not rested on its goal (``rested``) learns a new way alone,
    as in stage 1, to its goal on the grid with the goals of every other robot that rests on it
    by ``area.t_start`` blocked; the ways are kept if all are learned and add fewer steps to
    their robots' costs than ``window_extra_steps`` (what the area's cheapest plan adds). A way
    leaves the current paths at the latest step up to ``t_start`` from which the shortest way
    round arrives soonest (:func:`_leaving_step`), so the paths keep what they can of the
    conflicts settled before; the new ways' conflicts are the next round's, like any segment's.
    Nor are ways kept that meet more robots than ``limits`` allow."""
    passers = [robot for robot, rest in zip(area.robots, rested) if not rest]
    costs = plan.costs
    blocked = problem.grid.copy()
    resting = [robot for robot in range(plan.n_robots) if robot not in passers and costs[robot] <= area.t_start]
    for robot in resting:
        blocked[problem.goals[robot]] = True
    for robot in passers:
        blocked[problem.goals[robot]] = False
    t_start = min(_leaving_step(plan, robot, blocked, problem.goals[robot], area.t_start) for robot in passers)
    entries = [plan.position(robot, t_start) for robot in passers]
    for entry in entries:
        blocked[entry] = False
    record: dict[str, Any] = {
        "robots": [robot + 1 for robot in passers],
        "blocked_goals_of": [robot + 1 for robot in resting],
        "area_extra": int(window_extra_steps),
        "t_start": t_start,
    }
    ways, env_steps = _ways_round(problem, passers, entries, blocked, context, round_name, record)
    if ways is None:
        return _Rerouted(None, env_steps, record)
    added = sum(t_start + len(way) - 1 - costs[robot] for robot, way in zip(passers, ways))
    record |= {"env_steps": env_steps, "extra": int(added)}
    if added >= window_extra_steps:
        record["result"] = f"kept to the area: ways around them add {added} steps, its plan {window_extra_steps}"
        return _Rerouted(None, env_steps, record)
    # the window runs until every passer is on its goal, on the new way and on the old path
    t_end = max(max(t_start + len(way), len(plan.paths[robot])) for robot, way in zip(passers, ways)) - 1
    whole = CollisionArea(
        tuple(passers), (0, problem.grid.shape[0]), (0, problem.grid.shape[1]), t_start, t_end, area.conflict_cells
    )
    segments = tuple(way + (way[-1],) * (t_end - t_start + 1 - len(way)) for way in ways)
    allowed = limits.allowed(window_extra_steps - added)
    if allowed is not None and _meets_too_many(plan, area, whole, segments, allowed, record):
        return _Rerouted(None, env_steps, record)
    record["result"] = f"rerouted: {added} steps more against the area's {window_extra_steps}"
    return _Rerouted(Replan(whole, segments, StageReport(STAGE, 0.0, env_steps, True, {})), env_steps, record)


def _ways_round(
    problem: PlanningProblem,
    passers: Sequence[int],
    entries: Sequence[Cell],
    blocked: np.ndarray,
    context: RunContext,
    round_name: str,
    record: dict[str, Any],
) -> tuple[list[Path] | None, int]:
    """Each passer's way from its entry to its goal on ``blocked``, learned alone as in stage
    1, and the env steps trained; ``None`` (the reason in ``record``) once one has none."""
    ways: list[Path] = []
    env_steps = 0
    for robot, entry in zip(passers, entries):
        goal = problem.goals[robot]
        shortest = int(distance_map(blocked, goal)[entry])
        if shortest == UNREACHABLE:
            record["result"] = f"robot {robot + 1} has no way to its goal around the resting robots: not trained"
            return None, env_steps
        way: Path | None = (entry,)
        if shortest:
            seed = robot_seed(context.seed, zlib.crc32(f"{round_name}/{robot}/reroute".encode()))
            name = f"{round_name}_robot{robot + 1}reroute_group"
            way, steps, _ = learn_one_path(blocked, entry, goal, shortest, context, seed, name)
            env_steps += steps
        if way is None:
            record |= {"env_steps": env_steps, "result": f"robot {robot + 1} learned no way around them"}
            return None, env_steps
        ways.append(way)
    return ways, env_steps


def _meets_too_many(
    plan: Plan, area: CollisionArea, whole: CollisionArea, segments: tuple[Path, ...], allowed: int, record: dict
) -> bool:
    """Whether the passers' new ways meet more robots (the group aside) than their current
    paths do plus ``allowed``; the reason in ``record`` if so."""
    passers = whole.robots
    before = set(conflict_partners(passers, detect_conflicts(plan))) - set(area.robots)
    rerouted = splice_paths(plan, passers, whole.t_start, whole.t_end, segments)
    after = set(conflict_partners(passers, detect_conflicts(rerouted)))
    record["partners"] = [sorted(robot + 1 for robot in before), sorted(robot + 1 for robot in after)]
    if len(after) <= len(before) + allowed:
        return False
    record["result"] = (
        f"kept to the area: the ways meet {len(after)} other robots, the paths {len(before)} ({allowed} more allowed)"
    )
    return True


def _leaving_step(plan: Plan, robot: int, blocked: np.ndarray, goal: Cell, latest: int) -> int:
    """The latest step up to ``latest`` from whose cell on ``robot``'s path the shortest way to
    ``goal`` on ``blocked`` arrives soonest (``latest`` if none has a way): the longer the robot
    keeps to its path towards a blocked cell, the longer its way round may be."""
    distances = distance_map(blocked, goal)
    arrivals = [
        (t + int(distances[plan.position(robot, t)]), -t)
        for t in range(latest + 1)
        if distances[plan.position(robot, t)] != UNREACHABLE
    ]
    return -min(arrivals)[1] if arrivals else latest


def reroute_group(group: GroupReplanning, attempt: Attempt) -> Replan | None:
    """``reroute_around_rest``, once: where the area's cheapest plan moves a robot off the goal
    it rested on, the group's other robots trained a way round on the whole map first."""
    if group.reroute_tried or attempt.record.get("resting_robots_stay") is not False:
        return None
    group.reroute_tried = True
    group.assists.use("reroute_gated_by_search")
    settings, area = group.settings, attempt.area
    rerouted = reroute_passers(
        group.problem, group.plan, area, attempt.rested, window_extra(group.plan, area, attempt.lowest_cost),
        group.context, group.round_name,
        RerouteLimits(settings.reroute_more_partners, settings.reroute_steps_per_partner),
    )  # fmt: skip
    attempt.record["reroute"] = rerouted.record
    group.env_steps += rerouted.env_steps
    if rerouted.replan is None:
        return None
    attempt.record["result"] = "not trained: rerouted around the resting robots"
    return replace(rerouted.replan, report=group.report(True))
