"""The collision area of a group, its window env with the other robots' confirmed paths, and its training budget."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from dcte_sb3.envs import JointActionGridEnv, SpaceTimeReservations, path_footprint
from dcte_sb3.plans.plan import CollisionArea, Conflict, Path, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.stages.replan.settings import ConfirmedAs, HeldExits

if TYPE_CHECKING:
    from dcte_sb3.rl.callbacks import GreedyRollout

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


def window_segments(area: CollisionArea, plan: GreedyRollout, wait_to_ends: bool = False) -> tuple[Path, ...]:
    """A solved plan of ``area``'s window as its robots' segments, in map cells; with
    ``wait_to_ends`` (``hold_local_goals=all``, whose env holds every exit to its end step) each
    robot that arrives before its end step waits on its exit up to it, as a plan of no step does.

    A plan of no step (the window's env was solved at its reset: each robot ends the window on
    the cell it starts it on) keeps each robot waiting on its cell up to its end step, so that
    the rest of its path keeps its timing, rather than cut its excursion out. Neither is checked
    against the other robots unless the env holds the exits (``hold_local_goals``): else it
    counts a robot's exit from the window's start, so a robot may wait where another passes,
    and the next round's conflict detection finds it. On the dense tuning maps the waits solved
    more runs than the cut, or than waits only where no other robot passes
    (benchmarks/notes/2026-12-25-refused-plans-and-recurring-groups.md). Stage 4 drops the
    waits where that adds no conflict
    (:func:`~dcte_sb3.plans.splice.remove_needless_waits`).
    """
    paths = [[area.to_global(cell) for cell in plan.path(k)] for k in range(len(area.robots))]
    if wait_to_ends or len(plan.positions) == 1:
        paths = [path + path[-1:] * (end - area.t_start + 1 - len(path)) for path, end in zip(paths, area.robot_ends)]
    return tuple(tuple(path) for path in paths)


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
    hold_local_goals: HeldExits = "none",
) -> JointActionGridEnv:
    """The joint env of ``area``: its window of the grid, each robot from its cell at
    ``t_start`` to its cell at its end step, the confirmed robots' paths as obstacles, and the
    robots' exits held to their end steps where ``hold_local_goals`` says (the env's
    ``goals_held_to``, its clock starting at ``t_start``)."""
    static, reservations = confirmed_obstacles(problem, plan, area, confirmed_paths_as, safety_margin, unconfirmed)
    window = problem.grid[area.rows[0] : area.rows[1], area.cols[0] : area.cols[1]]
    starts = [area.to_local(plan.position(robot, area.t_start)) for robot in area.robots]
    goals = [area.to_local(plan.position(robot, end)) for robot, end in zip(area.robots, area.robot_ends)]
    if hold_local_goals == "all" or (hold_local_goals == "unmoved" and starts == goals):
        options = {**options, "goals_held_to": [end - area.t_start for end in area.robot_ends]}
    return JointActionGridEnv(window, starts, goals, static_reserved=static, reservations=reservations, **options)


@dataclass(frozen=True)
class WindowRules:
    """How a window's joint env is built, beside its area: the joint env's ``options``, how
    the confirmed paths become obstacles and their safety margin, whether the robots' exits are
    held to their end steps (the settings' knobs), and the conflict partners left out of the
    confirmed paths (``unconfirmed``)."""

    options: dict[str, Any] = field(default_factory=dict)
    confirmed_paths_as: ConfirmedAs = "reservations"
    safety_margin: int = 0
    unconfirmed: tuple[int, ...] = ()
    hold_local_goals: HeldExits = "none"

    def env(self, problem: PlanningProblem, plan: Plan, area: CollisionArea) -> JointActionGridEnv:
        """The joint env of ``area`` under these rules (:func:`window_env`)."""
        return window_env(
            problem,
            plan,
            area,
            self.options,
            self.confirmed_paths_as,
            self.safety_margin,
            self.unconfirmed,
            self.hold_local_goals,
        )


REFERENCE_AREA_CELLS = 25


def joint_budget(pair_timesteps: int, area: CollisionArea) -> int:
    """Training steps for ``area``'s robots: ``pair_timesteps`` for a pair in 5 x 5 cells,
    times ``robots - 1`` (a robot alone as a pair), times the area's cells over 25 (at least once)."""
    rows, cols = area.shape
    return int(round(pair_timesteps * pairs(area) * max(1.0, rows * cols / REFERENCE_AREA_CELLS)))


def pairs(area: CollisionArea) -> int:
    return max(1, len(area.robots) - 1)


def rested_on_goal(plan: Plan, area: CollisionArea) -> tuple[int, ...]:
    """Per robot of ``area``, the steps it has rested on its goal for good when the window
    starts (0 if it has not arrived for good by then). Such a robot that steps aside in the
    window arrives anew, and its cost in the whole plan grows by those steps as well: costing
    it the window's few steps alone is how a plan came to park a robot on its goal and, fifty
    steps on, move it aside for a robot that could have passed it."""
    costs = plan.costs
    return tuple(max(0, area.t_start - costs[robot]) for robot in area.robots)


def segment_cost(plan: Plan, robot: int, t_start: int, end: int, rested: int) -> int:
    """What ``robot``'s current segment from ``t_start`` to ``end`` costs as a window plan: the
    steps until it stays on its end cell, plus ``rested`` if it leaves a goal it rested on."""
    segment = [plan.position(robot, t) for t in range(t_start, end + 1)]
    arrival = len(segment) - 1
    while arrival > 0 and segment[arrival - 1] == segment[-1]:
        arrival -= 1
    return arrival + (rested if arrival > 0 else 0)


def window_extra(plan: Plan, area: CollisionArea, window_cost: int) -> int:
    """What a window plan of ``area`` costing ``window_cost`` adds to the whole plan's sum of
    costs: its cost less that of the robots' current segments there (:func:`segment_cost`)."""
    current = sum(segment_cost(plan, robot, area.t_start, end, 0) for robot, end in zip(area.robots, area.robot_ends))
    return window_cost - current
