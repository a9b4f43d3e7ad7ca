"""Stage 3 of DCTE: the robots of one conflict cluster replan jointly inside a collision area.

``replan_jointly`` trains a joint-action PERDQN (5 actions per robot, ``5**k`` joint actions) in
a :class:`JointActionGridEnv` cut out of the grid around the cluster's conflicts, from each
robot's cell where the window starts to its cell where it ends, with the confirmed paths of all
other robots as obstacles: as space-time reservations, as the paper's static obstacles (their
cells plus a safety margin), or both. When no joint plan is found, training is retried with a
new seed on a larger area (``seeds_per_area`` tries per area), a bounded number of times, and
with the agent's ``joint_retry_model`` (the tuned preset: twice the gradient steps). When those
are spent, the group splits (``alone_attempts``): one robot replans alone around the others'
paths, where the search finds it a plan.
Before it trains on an area, an exhaustive search over the window's joint states
(:mod:`dcte_sb3.envs.search`) says whether any joint plan exists there, and what the cheapest
one costs: an area without one is skipped at once for the next larger one (up to ``max_areas``),
where training on it would spend a whole attempt to learn nothing, and a training stops as soon
as its greedy plan costs no more than the cheapest, since it cannot improve. The search only
decides that; the plan is always the learner's. Each solved greedy plan is judged without the
waits and loops it does not need (dropped wherever the plan stays valid in the area, as stage 4
does to the spliced plan), so a training ends on a plan that stage 4 would have made as cheap as
any. A robot that has rested on its goal before the window and steps off it arrives anew, so
plans are costed with its rest (:func:`rested_on_goal`), and where a plan without such a step is
as cheap as any, the learner is rewarded against it. The conflict partners that no other group
replans in the same round keep their paths; with ``confirm_idle_partners`` a group is held to
them wherever the search finds a joint plan that is, in as few joint steps as without them.
While an attempt trains and one of the run's workers has no job, the next attempt trains
ahead on it, presuming this one learns no plan (:mod:`dcte_sb3.pipeline.ahead`): the same
replan as attempts in turn, sooner.
``replan_prioritized`` is the classical alternative (prioritized planning with space-time A*)
with the same interface.
"""

from __future__ import annotations

import functools
import pathlib
import re
import shutil
import time
import zlib
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs import JointActionGridEnv, SpaceTimeReservations, path_footprint
from dcte_sb3.envs.search import (
    SearchLimitReached,
    fewest_steps_to_success,
    is_valid_joint_plan,
    lowest_sum_of_costs,
)
from dcte_sb3.pipeline.ahead import PresumedFailed, TrainAhead, can_fork, left_behind, settled_in_fork
from dcte_sb3.pipeline.assists import AssistLog, env_assists, search_tag
from dcte_sb3.pipeline.astar import space_time_astar
from dcte_sb3.pipeline.conflicts import detect_conflicts
from dcte_sb3.pipeline.individual import learn_one_path, robot_seed
from dcte_sb3.pipeline.plan import CollisionArea, Conflict, Path, Plan, StageReport
from dcte_sb3.pipeline.problem import PlanningProblem, RunContext
from dcte_sb3.pipeline.replan_settings import DEFAULTS, ConfirmedAs, JointReplanSettings
from dcte_sb3.pipeline.splice import revisit_cuts, splice_paths
from dcte_sb3.pipeline.workers import spare_workers_tracked
from dcte_sb3.rl.agent import joint_agent, model_changes, model_factory
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.rl.training import TrainingResult, train_on_grid
from dcte_sb3.world.grid import UNREACHABLE, Cell, distance_map

STAGE = "joint_replanning"


@dataclass(frozen=True)
class Replan:
    """Stage 3's output for one cluster: new segments for ``area.robots``, or ``None`` on failure.

    Each segment runs from the robot's cell at ``area.t_start`` to its cell at its end step
    (``area.robot_ends``).
    """

    area: CollisionArea
    segments: tuple[Path, ...] | None
    report: StageReport


def collision_area(
    problem: PlanningProblem,
    plan: Plan,
    cluster: Sequence[int],
    conflicts: Sequence[Conflict],
    margin: int,
    max_conflict_steps: int | None = None,
) -> CollisionArea:
    """The window around ``cluster``'s conflicts: ``margin`` steps before the first and after the
    last, and the rectangle holding the conflict cells grown by ``margin`` and every cluster
    robot's path over those steps.

    :param max_conflict_steps: the window takes only the conflicts at most this many steps after
        the cluster's first (``None``: all of them); the later ones are the next round's. Two
        robots on one route in step are in conflict at every step of it, and a window over all
        of it is a learning problem of the route's length. Cut short, the window ends with both
        robots on one cell, so the later robot in ``cluster`` order ends where its path is a step
        or more earlier (:attr:`CollisionArea.ends`): it leaves the window following the other.
    """
    own = sorted((c for c in conflicts if set(c.robots) <= set(cluster)), key=lambda c: c.t)
    if not own:
        raise ValueError(f"no conflict among robots {[r + 1 for r in cluster]}")
    if max_conflict_steps is not None:
        own = [c for c in own if c.t <= own[0].t + max_conflict_steps]
    robots = tuple(sorted(cluster))
    t_start = max(0, own[0].t - margin)
    t_end = max(c.t + (c.kind == "swap") for c in own) + margin
    ends = _distinct_ends(plan, robots, t_start, t_end)
    cells = [cell for c in own for cell in c.cells]
    cells += [plan.position(robot, t) for robot in robots for t in range(t_start, t_end + 1)]
    array = np.asarray(cells)
    rows, cols = problem.grid.shape
    conflict_rows = [cell[0] for c in own for cell in c.cells]
    conflict_cols = [cell[1] for c in own for cell in c.cells]
    row_range = (
        max(0, min(array[:, 0].min(), min(conflict_rows) - margin)),
        min(rows, max(array[:, 0].max(), max(conflict_rows) + margin) + 1),
    )
    col_range = (
        max(0, min(array[:, 1].min(), min(conflict_cols) - margin)),
        min(cols, max(array[:, 1].max(), max(conflict_cols) + margin) + 1),
    )
    return CollisionArea(
        robots=robots,
        rows=(int(row_range[0]), int(row_range[1])),
        cols=(int(col_range[0]), int(col_range[1])),
        t_start=int(t_start),
        t_end=int(t_end),
        conflict_cells=tuple(dict.fromkeys(tuple(map(int, cell)) for c in own for cell in c.cells)),
        ends=() if all(end == t_end for end in ends) else ends,
    )


def _distinct_ends(plan: Plan, robots: Sequence[int], t_start: int, t_end: int) -> tuple[int, ...]:
    """Each robot's end step: ``t_end``, or the latest earlier step whose cell no robot before it
    ends on (``t_end`` again when there is none; the joint env then refuses the shared goal)."""
    taken: set[tuple[int, int]] = set()
    ends = []
    for robot in robots:
        end = next(
            (t for t in range(t_end, t_start - 1, -1) if plan.position(robot, t) not in taken),
            t_end,
        )
        taken.add(plan.position(robot, end))
        ends.append(end)
    return tuple(ends)


def conflict_partners(group: Sequence[int], conflicts: Sequence[Conflict]) -> tuple[int, ...]:
    """The robots outside ``group`` that are in conflict with one of its robots."""
    members = set(group)
    return tuple(sorted({r for c in conflicts if members & set(c.robots) for r in c.robots} - members))


def confirmed_obstacles(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    confirmed_as: ConfirmedAs,
    safety_margin: int,
    unconfirmed: Sequence[int] = (),
) -> tuple[np.ndarray | None, SpaceTimeReservations | None]:
    """The other robots' paths, cut to the area's window: a static mask and/or reservations.

    Robots in ``unconfirmed`` (those in conflict with the area's robots, when a cluster is
    replanned a group at a time) are left out: their paths are not confirmed, they will be
    replanned themselves, and holding the group to them can leave its window without any joint
    plan (a partner crossing a robot's local goal just after the window ends).
    """
    others = [robot for robot in range(plan.n_robots) if robot not in area.robots and robot not in unconfirmed]
    if not others:
        return None, None
    window = np.s_[area.rows[0] : area.rows[1], area.cols[0] : area.cols[1]]
    static = None
    reservations = None
    if confirmed_as in ("static", "both"):
        footprint = path_footprint([plan.paths[robot] for robot in others], problem.grid.shape, safety_margin)
        static = footprint[window].copy()
        # The cluster's own local starts and goals must stay usable, even beside a confirmed path.
        for robot, end in zip(area.robots, area.robot_ends):
            for t in (area.t_start, end):
                static[area.to_local(plan.position(robot, t))] = False
    if confirmed_as in ("reservations", "both"):
        # Robots of other clusters may still conflict among themselves: their paths are the best
        # guess there is, and the next round of conflict detection settles what is left.
        full = SpaceTimeReservations.from_paths(
            [plan.paths[robot] for robot in others], problem.grid.shape, overlap="keep_first"
        )
        first = min(area.t_start, full.horizon - 1)
        reservations = SpaceTimeReservations(full.holder[first:, window[0], window[1]].copy())
    return static, reservations


def window_env(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    options: dict[str, Any],
    confirmed_paths_as: ConfirmedAs = "reservations",
    safety_margin: int = 0,
    unconfirmed: Sequence[int] = (),
) -> JointActionGridEnv:
    """The joint env of ``area``: its window of the grid, each robot from its cell at
    ``t_start`` to its cell at its end step, the confirmed robots' paths as obstacles."""
    static, reservations = confirmed_obstacles(problem, plan, area, confirmed_paths_as, safety_margin, unconfirmed)
    window = problem.grid[area.rows[0] : area.rows[1], area.cols[0] : area.cols[1]]
    starts = [area.to_local(plan.position(robot, area.t_start)) for robot in area.robots]
    goals = [area.to_local(plan.position(robot, end)) for robot, end in zip(area.robots, area.robot_ends)]
    return JointActionGridEnv(window, starts, goals, static_reserved=static, reservations=reservations, **options)


REFERENCE_AREA_CELLS = 25


def joint_budget(pair_timesteps: int, area: CollisionArea) -> int:
    """Training steps for ``area``'s robots: ``pair_timesteps`` for a pair in 5 x 5 cells,
    times ``robots - 1`` (a robot alone as a pair), times the area's cells over 25 (at least once)."""
    rows, cols = area.shape
    return int(round(pair_timesteps * _pairs(area) * max(1.0, rows * cols / REFERENCE_AREA_CELLS)))


def _pairs(area: CollisionArea) -> int:
    return max(1, len(area.robots) - 1)


@settled_in_fork
def replan_jointly(
    problem: PlanningProblem,
    plan: Plan,
    cluster: Sequence[int],
    conflicts: Sequence[Conflict],
    context: RunContext,
    *,
    round_name: str = "stage3",
    replanned: Collection[int] | None = None,
    **knobs: Any,
) -> Replan:
    """Joint PERDQN replanning of ``cluster`` in its collision area; see the module docstring.

    One attempt after another: the schedule (:meth:`_Group.next_attempt`) picks the area and
    whether the group or one robot alone trains; the area's search and the parts it gates
    (:func:`_prepare`) may skip the area, reroute the group or pick the robot alone; the attempt
    trains (:func:`_training`, :func:`_train_attempt`) and a learned plan ends the replanning
    (:func:`_finish`).

    :param knobs: the fields of :class:`~dcte_sb3.pipeline.replan_settings.JointReplanSettings`,
        where each is documented; a bad value is refused (``ValueError``) before anything trains.
    :param round_name: names the round's trainings (TensorBoard runs, models, seeds).
    :param replanned: the robots that other groups replan this round, from the pipeline
        (``None``: not known, and no partner is held to its path).
    """
    group = _Group.start(problem, plan, cluster, conflicts, context, round_name, replanned, knobs)
    while group.next_attempt():
        attempt = group.open_attempt()
        prepared = _prepare(group, attempt)
        if isinstance(prepared, Replan):
            return prepared
        if prepared is _SKIP:
            continue
        group.count_attempt(attempt)
        training = _training(group, attempt)
        result, fork = _train_attempt(training, context)
        replan = _finish(group, attempt, training, result, fork)
        if replan is not None:
            return replan
    return Replan(group.last_area(), None, group.report(False))


@dataclass
class _Group:
    """One group's replanning so far: its settings, the agents its attempts train, the record,
    and where the schedule stands (the area, its seeds, whether the group has split into robots
    alone, and which of the search's parts have had their turn)."""

    problem: PlanningProblem
    plan: Plan
    cluster: tuple[int, ...]
    conflicts: tuple[Conflict, ...]
    context: RunContext
    round_name: str
    settings: JointReplanSettings
    assists: AssistLog
    details: dict[str, Any]
    agent: Any
    options: dict[str, Any]
    retry_agent: Any
    retried: dict[str, Any]
    retried_env: dict[str, Any]
    #: the conflict partners left out of the confirmed paths; ``idle``: those held to theirs
    partners: tuple[int, ...]
    idle: tuple[int, ...]
    started: float
    env_steps: int = 0
    leave_reward_learned_nothing: bool = False
    # trainings so far, none of which has learned a plan (one that does ends the replanning)
    trainings: int = 0
    alone_trainings: int = 0
    area_index: int = 0
    seeds_on_area: int = 0
    splitting: bool = False
    alone_first_tried: bool = False
    reroute_tried: bool = True
    blocker_sought: bool = True
    seek_blocker_first: bool = False
    # the first area's blocking robot, once searched for: the same answer for the fallback
    first_area_blocker: tuple[int, int] | None = None
    first_area_searched: bool = False
    areas: list[CollisionArea] = field(default_factory=list)

    @classmethod
    def start(cls, problem, plan, cluster, conflicts, context, round_name, replanned, knobs) -> _Group:
        settings = JointReplanSettings(**knobs)
        assists = AssistLog(stage3_assists(context.agent, **settings.as_keywords()))
        details: dict[str, Any] = {
            "planner": "joint_per_dqn" + search_tag(assists.declared),
            "robots": [robot + 1 for robot in cluster],
            "attempts": [],
        }
        agent, options = joint_agent(context.agent, settings.model, settings.env)
        retry_agent, retry_options = joint_agent(
            context.agent, settings.model, settings.env, retry=True, retry_model=settings.retry_model
        )
        partners = conflict_partners(cluster, conflicts)
        if partners:
            details["unconfirmed"] = [robot + 1 for robot in partners]
        # the partners whose paths stay this round, if they may be held to (see confirm_idle_partners)
        idle: tuple[int, ...] = ()
        if settings.confirm_idle_partners and settings.search_areas and replanned is not None:
            idle = tuple(robot for robot in partners if robot not in set(replanned))
        blocker_sought = not (settings.unconfirm_blocker and settings.search_areas)
        return cls(
            problem, plan, tuple(cluster), tuple(conflicts), context, round_name, settings, assists, details,
            agent, options, retry_agent, model_changes(agent, retry_agent),
            {key: value for key, value in retry_options.items() if options.get(key) != value},
            partners, idle, started=time.perf_counter(),
            reroute_tried=not (settings.reroute_around_rest and settings.search_areas),
            blocker_sought=blocker_sought,
            seek_blocker_first=not blocker_sought and settings.blocker_above_steps is not None,
        )  # fmt: skip

    def next_attempt(self) -> bool:
        """Whether an attempt follows, on area ``area_index``: the group's joint trainings
        (``max_attempts`` over ``max_areas``), then its robots alone (``alone_attempts``), and
        once both are spent with nothing trained, the same again with the blocking robot left out
        (``unconfirm_blocker``)."""
        settings = self.settings
        while True:
            spent = False
            if not self.splitting and (
                self.trainings >= settings.max_attempts or self.area_index >= settings.max_areas
            ):
                if settings.alone_attempts and len(self.cluster) >= 2:
                    self.splitting, self.area_index, self.seeds_on_area = True, 0, 0  # one robot at a time
                else:
                    spent = True
            if self.splitting and (
                self.alone_trainings >= settings.alone_attempts or self.area_index >= settings.max_areas
            ):
                spent = True
            if not spent:
                return True
            blocker = self._fallback_blocker()
            if blocker is None:
                return False
            self.leave_out(blocker[0])

    def _fallback_blocker(self) -> tuple[int, int] | None:
        """Nothing trained, as the search found no plan anywhere with the others confirmed: the
        robot to leave out of them, once (``None``: none, or sought already)."""
        if self.blocker_sought or self.trainings or self.alone_trainings:
            return None
        self.blocker_sought = True
        if self.first_area_searched:
            return self.first_area_blocker
        return self.blocking_robot(self.area(0))

    def blocking_robot(self, area: CollisionArea) -> tuple[int, int] | None:
        with self.assists.timed("robot_left_out_by_search"):
            return _blocking_robot(
                self.problem, self.plan, area, self.options, self.settings.confirmed_paths_as,
                self.settings.safety_margin, self.partners, self.context.deadline,
            )  # fmt: skip

    def leave_out(self, robot: int) -> None:
        """Leave ``robot`` out of the confirmed paths, and start the schedule again."""
        self.partners = _unconfirm(self.details, self.partners, robot)
        self.splitting, self.area_index, self.seeds_on_area = False, 0, 0

    def area(self, index: int) -> CollisionArea:
        margin = self.settings.margin + index * self.settings.growth
        return collision_area(
            self.problem, self.plan, self.cluster, self.conflicts, margin, self.settings.max_conflict_steps
        )

    def open_attempt(self) -> _Attempt:
        area = self.area(self.area_index)
        self.areas.append(area)
        record: dict[str, Any] = {"rows": list(area.rows), "cols": list(area.cols), "t": [area.t_start, area.t_end]}
        if area.ends:
            record["ends"] = list(area.ends)
        self.details["attempts"].append(record)
        rested = rested_on_goal(self.plan, area)
        if any(rested):
            record["rested"] = list(rested)
        area_env = functools.partial(window_env, self.problem, self.plan, area)
        return _Attempt(len(self.details["attempts"]) - 1, area, record, rested, area_env, self.partners)

    def skip_area(self, attempt: _Attempt, why: str) -> object:
        """An area without a joint env or plan is left at once, untrained: it is no attempt, and
        a new seed would not change it."""
        attempt.record["result"] = why
        self.area_index, self.seeds_on_area = self.area_index + 1, 0
        return _SKIP

    def count_attempt(self, attempt: _Attempt) -> None:
        """An area that trains gets ``seeds_per_area`` attempts; a robot alone first is none of
        them, and the group trains on the same area after it."""
        if not attempt.first_alone:
            self.seeds_on_area += 1
            if self.seeds_on_area == self.settings.seeds_per_area:
                self.area_index, self.seeds_on_area = self.area_index + 1, 0

    def last_area(self) -> CollisionArea:
        return self.areas[-1] if self.areas else self.area(0)

    def report(self, success: bool) -> StageReport:
        return _stage_report(self.started, self.env_steps, success, self.details, self.assists)


#: what a part gives back for an area it leaves untrained
_SKIP = object()


@dataclass
class _Attempt:
    """One attempt: its area and record, and what the search and its parts made of the area."""

    index: int
    area: CollisionArea
    record: dict[str, Any]
    rested: tuple[int, ...]
    area_env: functools.partial
    unconfirmed: tuple[int, ...]
    #: the robot that trains alone (the schedule's split, or ``alone_first``)
    alone: _AloneArea | None = None
    first_alone: bool = False
    probe: JointActionGridEnv | None = None
    lowest_cost: int | None = None


def _prepare(group: _Group, attempt: _Attempt) -> Replan | object | None:
    """The area's search and the parts it gates, before the attempt trains: ``_SKIP`` for an
    area left untrained, a :class:`Replan` where the group was rerouted, else ``None``."""
    if group.splitting:
        # the robots alone are searched instead: the joint search said its piece before
        with group.assists.timed("robot_alone_by_search"):
            attempt.alone = _robot_alone(group, attempt)
        if attempt.alone is None:
            return group.skip_area(
                attempt, "no robot of the group has a plan alone in this area (exhaustive search): not trained"
            )
        return None
    skipped = _search_jointly(group, attempt)
    if skipped is not None:
        return skipped
    rerouted = _reroute(group, attempt)
    if rerouted is not None:
        return rerouted
    _alone_first(group, attempt)
    attempt.first_alone = attempt.alone is not None
    return None


def _robot_alone(group: _Group, attempt: _Attempt) -> _AloneArea | None:
    settings = group.settings
    return _alone_in_area(
        group.problem, group.plan, attempt.area, group.options, settings.confirmed_paths_as,
        settings.safety_margin, group.partners, attempt.rested, group.context.deadline,
    )  # fmt: skip


def _search_jointly(group: _Group, attempt: _Attempt) -> object | None:
    """The area's joint env and, with ``search_areas``, its exhaustive search: the lowest cost
    a training may stop at, an area with no joint plan skipped, and on the first area a robot
    left out where its path blocks (``blocker_above_steps``). ``_SKIP`` or ``None``."""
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
        attempt.lowest_cost = _search_area(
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
            group.partners = _unconfirm(group.details, group.partners, blocker[0])
            record["result"] = f"not trained: robot {blocker[0] + 1} left out of the confirmed paths"
            return _SKIP
    if attempt.lowest_cost is None:
        return group.skip_area(attempt, "no joint plan in this area (exhaustive search): not trained")
    return None


def _reroute(group: _Group, attempt: _Attempt) -> Replan | None:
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
        more_partners=settings.reroute_more_partners, steps_per_partner=settings.reroute_steps_per_partner,
    )  # fmt: skip
    attempt.record["reroute"] = rerouted.record
    group.env_steps += rerouted.env_steps
    if rerouted.replan is None:
        return None
    attempt.record["result"] = "not trained: rerouted around the resting robots"
    return replace(rerouted.replan, report=group.report(True))


def _alone_first(group: _Group, attempt: _Attempt) -> None:
    """``alone_first``, once: one robot alone trains first where the search finds its plan as
    cheap as the group's cheapest, in at most ``alone_first_max_steps`` steps."""
    settings, record = group.settings, attempt.record
    if not settings.alone_first or group.alone_first_tried or record.get("lowest_cost") is None:
        return
    group.alone_first_tried = True
    with group.assists.timed("robot_alone_by_search"):
        candidate = _robot_alone(group, attempt)
    if (
        candidate is not None
        and candidate.record["window_cost"] <= record["lowest_cost"]
        and (
            settings.alone_first_max_steps is None or candidate.record["fewest_steps"] <= settings.alone_first_max_steps
        )
    ):
        attempt.alone = candidate


def _training(group: _Group, attempt: _Attempt) -> _Training:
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
    eps = _exploration_from_search(settings, attempt_agent, fewest_steps, record)
    if eps is not None:
        make_model = functools.partial(make_model, exploration_initial_eps=eps)
        group.assists.use("exploration_from_search")
    patience = _patience_from_search(settings, attempt_agent.early_stopping.patience, record)
    if patience is None:
        patience = attempt_agent.early_stopping.patience
    else:
        group.assists.use("patience_from_search")
    area, name = attempt.area, group.round_name
    return _Training(
        make_env=make_env,
        make_model=make_model,
        agent=attempt_agent,
        area=area,
        name=f"{name}_robots{'-'.join(str(r + 1) for r in area.robots)}_attempt{attempt.index + 1}",
        # its own seed per round, cluster and attempt: a retry is a new draw
        seed=robot_seed(context.seed, zlib.crc32(f"{name}/{min(group.cluster)}/{attempt.index}".encode())),
        patience=patience,
        lowest_cost=attempt.lowest_cost if settings.stop_at_known_cost else None,
        give_up_after=None if settings.give_up_steps is None else int(settings.give_up_steps) * _pairs(area),
        refine=functools.partial(_judged, attempt.probe, attempt.rested, settings.drop_needless_waits),
    )


def _group_env(group: _Group, attempt: _Attempt, fewest_steps: int | None, retrying: bool) -> functools.partial:
    """The group's joint env for the attempt: its idle partners held to their paths where the
    search allows (``confirm_idle_partners``), its rest rewards, and the retry env's options."""
    settings, record = group.settings, attempt.record
    held_started = time.perf_counter()
    held = _hold_idle_partners(
        attempt.area_env, group.options, settings.confirmed_paths_as, settings.safety_margin, group.idle,
        group.partners, attempt.rested, fewest_steps, group.context.deadline,
    )  # fmt: skip
    if group.idle and fewest_steps is not None:
        group.assists.use("idle_partners_by_search", time.perf_counter() - held_started)
    if held is not None:
        attempt.probe, attempt.unconfirmed, attempt.lowest_cost = held.env, held.unconfirmed, held.lowest_cost
        record |= held.record | {"confirmed_partners": [robot + 1 for robot in group.idle]}
    area_options = group.options | _rest_rewards(settings, attempt.rested, record, group.leave_reward_learned_nothing)
    if retrying and group.retried_env:
        area_options = area_options | group.retried_env
        record["retry_env"] = group.retried_env
    return functools.partial(
        attempt.area_env, area_options, settings.confirmed_paths_as, settings.safety_margin, attempt.unconfirmed
    )


def _finish(group: _Group, attempt: _Attempt, training: _Training, result: TrainingResult, fork: Any) -> Replan | None:
    """What the attempt's training came to: the group's plan if it learned one, else ``None``
    for the next attempt (or, where a fork went on ahead, the fork's outcome)."""
    record, context = attempt.record, group.context
    if fork is _PRESUMED:
        # this process is the fork: on as if the attempt had learned no plan
        group.details.setdefault("trained_ahead", []).append(attempt.index + 1)
        fork = None
    searched = record.get("lowest_cost") is not None or attempt.alone is not None
    _record_training_assists(group.assists, result, searched=searched)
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
        return None if outcome is None else _with_attempt(outcome, attempt.index, record, result.env_steps)
    if fork is not None:
        ran_s = fork.cancel()
        details = group.details
        details["trained_ahead_cancelled_s"] = round(details.get("trained_ahead_cancelled_s", 0.0) + ran_s, 3)
        _discard_later_attempts(context, group.round_name, group.cluster, attempt.index)
    record["result"] = f"solved in {result.best.steps} local steps"
    record["cost"] = result.best.cost
    record["first_success_step"] = result.first_success_step
    area = training.area
    segments = tuple(tuple(area.to_global(cell) for cell in result.best.path(k)) for k in range(len(area.robots)))
    return Replan(area, segments, group.report(True))


def _rest_rewards(
    settings: JointReplanSettings, rested: tuple[int, ...], record: dict[str, Any], learned_nothing: bool
) -> dict[str, Any]:
    """The joint-env options that charge a robot for stepping off a goal it has rested on
    (``rested_leave_reward``, ``rested_return_reward``), as recorded; ``{}`` where none apply.
    Where the cheapest plan moves a resting robot anyway (a one-cell corridor), stepping off is
    what the learner must do, and is not held against it; nor once an attempt with the reward
    has ``learned_nothing``, since a plan that steps off beats none."""
    if (
        not settings.rested_leave_reward
        or not any(rested)
        or record.get("resting_robots_stay") is False
        or learned_nothing
    ):
        return {}
    rewards = {"leave_goal_rewards": [settings.rested_leave_reward if r else 0.0 for r in rested]}
    if settings.rested_return_reward is not None:
        rewards["return_to_start_reward"] = settings.rested_return_reward
    record |= rewards
    return rewards


def _exploration_from_search(
    settings: JointReplanSettings, agent: Any, fewest_steps: int | None, record: dict[str, Any]
) -> float | None:
    """An attempt's initial exploration rate from its area's fewest joint steps
    (``initial_exploration_per_step``), at most the agent's, as recorded; ``None``: the agent's."""
    if settings.initial_exploration_per_step is None or not fewest_steps or "leave_goal_rewards" in record:
        return None
    eps = min(float(agent.model.exploration_initial_eps), settings.initial_exploration_per_step * fewest_steps)
    record["exploration_initial_eps"] = round(eps, 4)
    return eps


def _patience_from_search(settings: JointReplanSettings, patience: int | None, record: dict[str, Any]) -> int | None:
    """An attempt's early-stopping patience where the search found the area's lowest cost (a plan
    that cheap stops the training at once): ``patience_above_lowest`` if longer than the agent's
    ``patience``; ``None`` where it does not apply (the agent's)."""
    if patience is None or settings.patience_above_lowest is None or record.get("lowest_cost") is None:
        return None
    return max(int(patience), int(settings.patience_above_lowest))


@dataclass(frozen=True)
class _Training:
    """One attempt's training, as :func:`train_on_grid` runs it."""

    make_env: Callable[[], JointActionGridEnv]
    make_model: Callable[..., Any]
    agent: Any
    area: CollisionArea
    name: str
    seed: int
    patience: int | None
    lowest_cost: int | None
    give_up_after: int | None
    refine: Callable[[GreedyRollout], GreedyRollout]


#: the "fork" :func:`_train_attempt` gives back in a process that went on ahead of the attempt
_PRESUMED = object()


def _train_attempt(training: _Training, context: RunContext) -> tuple[TrainingResult, Any]:
    """Train one attempt, a spare worker going on ahead of it if there is one (presuming that it
    learns no plan: :mod:`dcte_sb3.pipeline.ahead`). Gives the result and the fork gone on ahead
    (``None``: none), or, in the fork itself, a presumed failure and ``_PRESUMED``."""
    ahead = TrainAhead() if can_fork() and spare_workers_tracked() else None
    agent, name = training.agent, training.name
    try:
        result = train_on_grid(
            training.make_env,
            training.make_model,
            total_timesteps=joint_budget(int(agent.joint_timesteps), training.area),
            n_envs=int(agent.n_envs),
            seed=training.seed,
            check_freq=int(agent.early_stopping.check_freq),
            patience=training.patience,
            tensorboard_log=context.tensorboard_dir,
            tb_log_name=name,
            progress_bar=context.progress_bar,
            model_path=None if context.models_dir is None else str(context.models_dir / f"{name}.zip"),
            deadline=context.deadline,
            lowest_cost=training.lowest_cost,
            give_up_after=training.give_up_after,
            refine=training.refine,
            callback=ahead,
        )
    except PresumedFailed as stopped:
        left_behind(stopped)
        return _PRESUMED_FAILURE, _PRESUMED
    except BaseException:
        if ahead is not None and ahead.fork is not None:
            ahead.fork.cancel()
        raise
    # the fork gone on ahead of this attempt, in the process that trained it
    return result, None if ahead is None else ahead.fork


def stage3_assists(agent: Any, **knobs: Any) -> tuple[str, ...]:
    """What :func:`replan_jointly`'s learners are told besides their rewards with these settings
    (:mod:`dcte_sb3.pipeline.assists`); a search-assisted one's planner is ``joint_per_dqn+search``.
    ``knobs`` are :class:`JointReplanSettings`' (the defaults for those not given), not checked:
    what a refused combination would declare is still told."""
    knob = DEFAULTS | knobs
    joint, options = joint_agent(agent, knob["model"], knob["env"])
    names = list(env_assists(options))
    stops = joint.early_stopping.patience is not None and knob["stop_at_known_cost"]
    if stops:
        # without the search, or where it is undecided, the known cost is the robots' own shortest paths
        names.append("stop_at_single_robot_lower_bound")
    if knob["search_areas"]:
        switched = (
            ("joint_search_feasibility", True),
            ("stop_at_search_optimum", stops),
            (
                "patience_from_search",
                knob["patience_above_lowest"] is not None and joint.early_stopping.patience is not None,
            ),
            ("exploration_from_search", knob["initial_exploration_per_step"] is not None),
            ("robot_left_out_by_search", knob["unconfirm_blocker"]),
            ("robot_alone_by_search", bool(knob["alone_attempts"]) or knob["alone_first"]),
            ("reroute_gated_by_search", knob["reroute_around_rest"]),
            ("idle_partners_by_search", knob["confirm_idle_partners"]),
        )
        names += [name for name, on in switched if on]
    if knob["drop_needless_waits"]:
        names.append("waits_dropped_by_plan_check")
    return tuple(names)


def joint_after_a_return(replan: Callable[..., Replan]) -> Callable[..., Replan]:
    """:func:`replan_jointly` for the rounds after one whose plan was an earlier round's (the
    DCTE rounds call it through the ``after_a_return`` attribute): without ``alone_first``, and
    with ``confirm_idle_partners`` where the area search is on (it needs it).

    A robot alone keeps its partner's path, so two partners that cross its route at different
    times can each be given way to in turn, round after round: on room-32-32-4 at 32 robots one
    robot alternated between two plans from round 10 to the last. And a pair that leaves out a
    partner no other group replans meets it again: on maze-32-32-2 and room-32-32-4 at 32
    robots three robots took turns, one pair a round, each ignoring the third, until
    ``max_rounds`` (benchmarks/notes/). Held to that partner's path, where the plan is no longer for
    it, the pair leaves the third no conflict to come back with."""
    keywords = getattr(replan, "keywords", {})
    wanted = {"alone_first": False}
    if keywords.get("search_areas", DEFAULTS["search_areas"]):
        wanted["confirm_idle_partners"] = True
    changes = {key: value for key, value in wanted.items() if keywords.get(key, DEFAULTS[key]) != value}
    return functools.partial(replan, **changes) if changes else replan


# What the DCTE rounds, the reports and the configuration reference ask of a stage-3 function,
# as attributes of it: its assists, its play after a returned plan, and the settings type its
# keywords build (checked when the pipeline is built; documented in docs/configuration.md).
replan_jointly.declared_assists = stage3_assists  # type: ignore[attr-defined]
replan_jointly.after_a_return = joint_after_a_return  # type: ignore[attr-defined]
replan_jointly.settings = JointReplanSettings  # type: ignore[attr-defined]


def _record_training_assists(assists: AssistLog, result: TrainingResult, searched: bool) -> None:
    """One training's uses: its env's distances, the stop at a known cost if that ended it
    (the search's where the area was ``searched``), and the plan check on a learned plan."""
    for name in assists.declared:
        if name.startswith("single_robot_distance_"):
            assists.use(name)
    if result.stopped_at_lowest_cost:
        assists.use("stop_at_search_optimum" if searched else "stop_at_single_robot_lower_bound")
    if result.best is not None and "waits_dropped_by_plan_check" in assists.declared:
        assists.use("waits_dropped_by_plan_check")


def _stage_report(
    started: float, env_steps: int, success: bool, details: dict[str, Any], assists: AssistLog
) -> StageReport:
    """Stage 3's report of one group, its assists as used up to now."""
    details["assists"] = assists.to_dict()
    return StageReport(STAGE, time.perf_counter() - started, env_steps, success, details)


# What a fork takes the attempt it went on ahead of to have come to (see dcte_sb3.pipeline.ahead)
_PRESUMED_FAILURE = TrainingResult(model=None, best=None, env_steps=0, first_success_step=None, wall_time_s=0.0)


def _with_attempt(replan: Replan, attempt: int, record: dict[str, Any], env_steps: int) -> Replan:
    """A fork's replan with the attempt it presumed failed as it was trained (``record``)."""
    details = dict(replan.report.details)
    attempts = list(details["attempts"])
    attempts[attempt] = record
    report = replace(
        replan.report, env_steps=replan.report.env_steps + env_steps, details=details | {"attempts": attempts}
    )
    return replace(replan, report=report)


def _discard_later_attempts(context: RunContext, round_name: str, cluster: Sequence[int], attempt: int) -> None:
    """Remove the models and TensorBoard runs of the group's attempts after ``attempt`` (0-based),
    which a cancelled fork trained ahead: attempts in turn would not have trained them."""
    named = re.compile(rf"{re.escape(round_name)}_robots([\d-]+)_attempt(\d+)(_\d+|\.zip)")
    members = {robot + 1 for robot in cluster}
    for folder in (context.tensorboard_dir, context.models_dir):
        if folder is None or not pathlib.Path(folder).is_dir():
            continue
        for entry in pathlib.Path(folder).iterdir():
            match = named.fullmatch(entry.name)
            if match is None or int(match[2]) <= attempt + 1:
                continue
            if {int(robot) for robot in match[1].split("-")} <= members:
                shutil.rmtree(entry) if entry.is_dir() else entry.unlink()


def window_extra(plan: Plan, area: CollisionArea, window_cost: int) -> int:
    """What a window plan of ``area`` costing ``window_cost`` adds to the whole plan's sum of
    costs: its cost less that of the robots' current segments there (:func:`_segment_cost`)."""
    current = sum(_segment_cost(plan, robot, area.t_start, end, 0) for robot, end in zip(area.robots, area.robot_ends))
    return window_cost - current


@dataclass(frozen=True)
class _Rerouted:
    """What :func:`reroute_passers` found: the new paths as a replan (``None``: keep to the
    area), the env steps it trained, and its attempt record."""

    replan: Replan | None
    env_steps: int
    record: dict[str, Any]


def reroute_passers(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    rested: Sequence[int],
    window_extra_steps: int,
    context: RunContext,
    round_name: str,
    more_partners: int | None = None,
    steps_per_partner: int | None = None,
) -> _Rerouted:
    """Each robot of ``area`` that has not rested on its goal (``rested``) learns a new way alone,
    as in stage 1, to its goal on the grid with the goals of every other robot that rests on it
    by ``area.t_start`` blocked; the ways are kept if all are learned and add fewer steps to
    their robots' costs than ``window_extra_steps`` (what the area's cheapest plan adds). A way
    leaves the current paths at the latest step up to ``t_start`` from which the shortest way
    round arrives soonest (:func:`_leaving_step`), so the paths keep what they can of the
    conflicts settled before; the new ways' conflicts are the next round's, like any segment's.
    Nor are ways in conflict with more robots, beyond those the passers' current paths are in
    conflict with (the group aside), than ``more_partners`` (``None``: any) plus one for every
    ``steps_per_partner`` steps they save against the area's plan (``None``: none)."""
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
    ways: list[Path] = []
    env_steps = 0
    for robot, entry in zip(passers, entries):
        goal = problem.goals[robot]
        shortest = int(distance_map(blocked, goal)[entry])
        if shortest == UNREACHABLE:
            record["result"] = f"robot {robot + 1} has no way to its goal around the resting robots: not trained"
            return _Rerouted(None, env_steps, record)
        way: Path | None = (entry,)
        if shortest:
            seed = robot_seed(context.seed, zlib.crc32(f"{round_name}/{robot}/reroute".encode()))
            name = f"{round_name}_robot{robot + 1}_reroute"
            way, steps, _ = learn_one_path(blocked, entry, goal, shortest, context, seed, name)
            env_steps += steps
        if way is None:
            record |= {"env_steps": env_steps, "result": f"robot {robot + 1} learned no way around them"}
            return _Rerouted(None, env_steps, record)
        ways.append(way)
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
    if more_partners is not None:
        if steps_per_partner is not None:
            more_partners += (window_extra_steps - added) // steps_per_partner
        before = set(conflict_partners(passers, detect_conflicts(plan))) - set(area.robots)
        rerouted = splice_paths(plan, whole.robots, t_start, t_end, segments)
        after = set(conflict_partners(passers, detect_conflicts(rerouted)))
        record["partners"] = [sorted(robot + 1 for robot in before), sorted(robot + 1 for robot in after)]
        if len(after) > len(before) + more_partners:
            record["result"] = (
                f"kept to the area: the ways meet {len(after)} other robots, the paths {len(before)}"
                f" ({more_partners} more allowed)"
            )
            return _Rerouted(None, env_steps, record)
    record["result"] = f"rerouted: {added} steps more against the area's {window_extra_steps}"
    return _Rerouted(Replan(whole, segments, StageReport(STAGE, 0.0, env_steps, True, {})), env_steps, record)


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


@dataclass(frozen=True)
class _AloneArea:
    """One robot of a group's area replanning alone, the group's others held to their paths."""

    area: CollisionArea
    env: JointActionGridEnv
    make_env: functools.partial
    lowest_cost: int
    rested: tuple[int, ...]
    record: dict[str, Any]


def _alone_in_area(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    options: dict[str, Any],
    confirmed_paths_as: ConfirmedAs,
    safety_margin: int,
    partners: Sequence[int],
    rested: tuple[int, ...],
    deadline: Deadline | None = None,
) -> _AloneArea | None:
    """The robot of ``area`` that replans alone most cheaply: its own env in the area (5 actions)
    with the group's other robots held to their current paths like confirmed ones, chosen by the
    search's lowest sum of costs of the window (its plan, the others' segments as they are);
    ``None`` when no robot of the group has a plan alone. A robot that stays on its goal after
    the window must find it free of the held paths for good (``final_goals``): else holding a
    robot that passes its goal later would seem solved at once."""
    best: tuple[tuple[int, int], _AloneArea] | None = None
    for k, robot in enumerate(area.robots):
        single = replace(area, robots=(robot,), ends=(area.robot_ends[k],) if area.ends else ())
        final = area.robot_ends[k] >= len(plan.paths[robot]) - 1
        alone_options = options | {"final_goals": [final]}
        make_env = functools.partial(
            window_env, problem, plan, single, alone_options, confirmed_paths_as, safety_margin, partners
        )
        searched = _searched_plan(make_env, (rested[k],), deadline)
        if searched is None:
            continue
        env, fewest, lowest = searched
        held_cost = sum(
            _segment_cost(plan, other, area.t_start, end, rest)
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
            best = key, _AloneArea(single, env, make_env, int(lowest), (rested[k],), record)
    return None if best is None else best[1]


def _searched_plan(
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


def _blocking_robot(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    options: dict[str, Any],
    confirmed_paths_as: ConfirmedAs,
    safety_margin: int,
    partners: Sequence[int],
    deadline: Deadline | None = None,
) -> tuple[int, int] | None:
    """The confirmed robot without whose path ``area`` holds the shortest joint plan (by the
    search: the fewest joint steps, then the lowest sum of costs, then the lowest number), and
    that plan's joint steps, or ``None`` when leaving out no single robot gives one. Only robots
    that are in the area's cells at some step of its window (or rest there after their paths
    end) are tried."""
    best: tuple[tuple[int, int, int], int] | None = None
    for robot in range(plan.n_robots):
        if robot in area.robots or robot in partners:
            continue
        if not any(area.contains(plan.position(robot, t)) for t in range(area.t_start, max(area.robot_ends) + 1)):
            continue
        make_env = functools.partial(
            window_env, problem, plan, area, options, confirmed_paths_as, safety_margin, (*partners, robot)
        )
        searched = _searched_plan(make_env, deadline=deadline)
        if searched is None:
            continue
        _, fewest, lowest = searched
        key = (fewest, lowest, robot)
        if best is None or key < best[0]:
            best = key, robot
    return None if best is None else (best[1], best[0][0])


def _unconfirm(details: dict[str, Any], partners: tuple[int, ...], blocker: int) -> tuple[int, ...]:
    """``partners`` and ``blocker``, whose path the group's areas no longer hold to, as recorded."""
    partners = (*partners, blocker)
    details["unconfirmed_blocker"] = blocker + 1
    details["unconfirmed"] = [robot + 1 for robot in partners]
    return partners


def _segment_cost(plan: Plan, robot: int, t_start: int, end: int, rested: int) -> int:
    """What ``robot``'s current segment from ``t_start`` to ``end`` costs as a window plan: the
    steps until it stays on its end cell, plus ``rested`` if it leaves a goal it rested on."""
    segment = [plan.position(robot, t) for t in range(t_start, end + 1)]
    arrival = len(segment) - 1
    while arrival > 0 and segment[arrival - 1] == segment[-1]:
        arrival -= 1
    return arrival + (rested if arrival > 0 else 0)


@dataclass(frozen=True)
class _HeldArea:
    """An area's joint env with the idle partners held to their paths, and what its search found."""

    env: JointActionGridEnv
    unconfirmed: tuple[int, ...]
    lowest_cost: int
    record: dict[str, Any]


def _hold_idle_partners(
    area_env: functools.partial,
    options: dict[str, Any],
    confirmed_paths_as: ConfirmedAs,
    safety_margin: int,
    idle: Sequence[int],
    partners: Sequence[int],
    rested: tuple[int, ...],
    fewest_steps: int | None,
    deadline: Deadline | None = None,
) -> _HeldArea | None:
    """The area with the ``idle`` partners' paths confirmed, if the search proves it holds a
    joint plan in ``fewest_steps`` (the area's without them); ``None`` if there are no idle
    partners, or no such plan. A longer plan is a harder learning problem: on room-32-32-4 at
    32 robots, held to them whatever the plan's length, 35 attempts gave up against 6 (benchmarks/notes/)."""
    if not idle or fewest_steps is None:
        return None
    unconfirmed = tuple(robot for robot in partners if robot not in idle)
    record: dict[str, Any] = {}
    try:
        env = area_env(options, confirmed_paths_as, safety_margin, unconfirmed)
    except ValueError:
        return None
    lowest_cost = _search_area(env, record, int(env.shortest_distances.sum()), rested, deadline)
    if record.get("lowest_cost") is None or record["fewest_steps"] > fewest_steps:
        return None
    return _HeldArea(env, unconfirmed, int(lowest_cost), record)


def rested_on_goal(plan: Plan, area: CollisionArea) -> tuple[int, ...]:
    """Per robot of ``area``, the steps it has rested on its goal for good when the window
    starts (0 if it has not arrived for good by then). Such a robot that steps aside in the
    window arrives anew, and its cost in the whole plan grows by those steps as well: costing
    it the window's few steps alone is how a plan came to park a robot on its goal and, fifty
    steps on, move it aside for a robot that could have passed it."""
    costs = plan.costs
    return tuple(max(0, area.t_start - costs[robot]) for robot in area.robots)


def _judged(
    env: JointActionGridEnv, rested: tuple[int, ...], drop_waits: bool, rollout: GreedyRollout
) -> GreedyRollout:
    """A solved rollout of ``env`` as stage 3 judges it: costed with ``rested``
    (:func:`rested_on_goal`), and without its needless waits if ``drop_waits``."""
    rollout = replace(rollout, rested=rested)
    return without_needless_waits(env, rollout) if drop_waits else rollout


def without_needless_waits(env: JointActionGridEnv, rollout: GreedyRollout) -> GreedyRollout:
    """``rollout`` (a solved one of ``env``) with waits and loops dropped, one robot's at a time,
    longest first, wherever the joint plan stays valid in ``env`` (:func:`is_valid_joint_plan`:
    the robots that arrive earlier then wait on their goals) and gets cheaper, until none can go."""
    paths = [rollout.path(robot) for robot in range(env.n_robots)]
    cost = rollout.cost
    improved = True
    while improved:
        improved = False
        for robot in range(env.n_robots):
            for first, second in revisit_cuts(paths[robot]):
                trial = paths[:robot] + [paths[robot][: first + 1] + paths[robot][second + 1 :]] + paths[robot + 1 :]
                shorter = _joint_positions(trial, env, rollout.rested)
                if shorter is not None and shorter.cost < cost and is_valid_joint_plan(env, shorter.positions):
                    paths, cost, improved = [shorter.path(k) for k in range(env.n_robots)], shorter.cost, True
                    break
    return GreedyRollout([list(step) for step in zip(*paths)], success=True, collided=False, rested=rollout.rested)


def _joint_positions(
    paths: list[list[tuple[int, int]]], env: JointActionGridEnv, rested: tuple[int, ...] = ()
) -> GreedyRollout | None:
    """Per-robot paths as one episode: each robot waits on its last cell once its path ends, and
    the episode ends at the first step with every robot on its goal (``None`` if there is none)."""
    horizon = max(len(path) for path in paths)
    padded = [path + [path[-1]] * (horizon - len(path)) for path in paths]
    goals = [tuple(map(int, goal)) for goal in env.goals]
    counts = [int(step) - env.start_time for step in env.goal_from]
    end = next(
        (
            t
            for t in range(horizon)
            if all(path[t] == goal and t >= first for path, goal, first in zip(padded, goals, counts))
        ),
        None,
    )
    if end is None:
        return None
    steps = [list(step) for step in zip(*(path[: end + 1] for path in padded))]
    return GreedyRollout(positions=steps, success=True, collided=False, rested=rested)


def _search_area(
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


def replan_prioritized(
    problem: PlanningProblem,
    plan: Plan,
    cluster: Sequence[int],
    conflicts: Sequence[Conflict],
    context: RunContext,
    round_name: str = "stage3",
    replanned: Collection[int] | None = None,
) -> Replan:
    """Prioritized planning: the cluster's robots, in order, take the least-arrival-time path by
    space-time A* around every path already fixed (the other robots' and the earlier ones').
    Every other robot's path is fixed, whether another group replans it or not (``replanned``
    is accepted for the stage-3 interface and not needed)."""
    start = time.perf_counter()
    area = collision_area(problem, plan, cluster, conflicts, margin=0)
    fixed = [plan.paths[robot] for robot in range(plan.n_robots) if robot not in cluster]
    new_paths: list[Path] = []
    for robot in area.robots:
        reservations = (
            SpaceTimeReservations.from_paths(fixed, problem.grid.shape, overlap="keep_first") if fixed else None
        )
        path = space_time_astar(problem.grid, problem.starts[robot], problem.goals[robot], reservations)
        if path is None:
            details = {"planner": "space_time_astar", "failed_robot": robot + 1}
            return Replan(area, None, StageReport(STAGE, time.perf_counter() - start, 0, False, details))
        fixed.append(path)
        new_paths.append(path)
    # The whole paths are replaced: the window is every step of the longest of old and new paths.
    t_end = max(max(len(p) for p in new_paths), plan.horizon + 1) - 1
    whole = CollisionArea(
        area.robots, (0, problem.grid.shape[0]), (0, problem.grid.shape[1]), 0, t_end, area.conflict_cells
    )
    segments = tuple(path + (path[-1],) * (t_end + 1 - len(path)) for path in new_paths)
    details = {"planner": "space_time_astar", "robots": [robot + 1 for robot in area.robots]}
    return Replan(whole, segments, StageReport(STAGE, time.perf_counter() - start, 0, True, details))
