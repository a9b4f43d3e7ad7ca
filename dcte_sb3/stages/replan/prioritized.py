"""Stage 3 by prioritized planning with space-time A*: the classical alternative, with the same
interface as :func:`~dcte_sb3.stages.replan.loop.replan_jointly`.
"""

from __future__ import annotations

import time
from collections.abc import Collection, Sequence

from dcte_sb3.envs import SpaceTimeReservations
from dcte_sb3.plans.plan import CollisionArea, Conflict, Path, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.search.astar import space_time_astar
from dcte_sb3.stages.replan.area import STAGE, Replan, collision_area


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
