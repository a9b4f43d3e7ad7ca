"""Conflict-Based Search (Sharon et al., 2015): the optimal classical planner the reports compare with.

The high level searches a binary constraint tree in order of sum of costs; each node holds one
constraint set and one path per robot, and its first vertex or swap conflict splits it in two.
The low level is a space-time A* per robot under its constraints. Costs follow this toolkit's
convention: a robot's cost is the step at which it last arrives at its goal, and it then stays
there, so a later vertex constraint on its goal makes it arrive after that step.
"""

from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from dcte_sb3.deadline import TimeLimitReached
from dcte_sb3.pipeline.base import Pipeline
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import Path, Plan, StageReport
from dcte_sb3.search.constrained_astar import Constraints, constrained_astar
from dcte_sb3.world.grid import Cell, distance_map


@dataclass(order=True)
class _Node:
    cost: int
    conflicts: int
    order: int
    constraints: tuple[Constraints, ...] = field(compare=False)
    paths: tuple[Path, ...] = field(compare=False)


@dataclass(frozen=True)
class CBSResult:
    """``plan`` is optimal when set; ``None`` with ``timed_out`` when the limit ran out first."""

    plan: Plan | None
    expanded: int
    timed_out: bool
    wall_time_s: float


def conflict_based_search(
    grid: np.ndarray, starts: list[Cell], goals: list[Cell], time_limit_s: float = 30.0, max_nodes: int = 200_000
) -> CBSResult:
    """An optimal (least sum of costs) conflict-free plan, within ``time_limit_s`` and ``max_nodes``."""
    started = time.perf_counter()
    distances = [distance_map(grid, goal) for goal in goals]
    counter = itertools.count()
    empty = Constraints()
    paths = []
    for robot, (start, goal) in enumerate(zip(starts, goals)):
        path = constrained_astar(grid, start, goal, empty, distances[robot])
        if path is None:
            return CBSResult(None, 0, False, time.perf_counter() - started)
        paths.append(path)
    root_plan = Plan(tuple(paths))
    root = _Node(
        root_plan.sum_of_costs, len(detect_conflicts(root_plan)), next(counter), (empty,) * len(starts), tuple(paths)
    )
    frontier = [root]
    expanded = 0
    while frontier:
        if time.perf_counter() - started > time_limit_s or expanded >= max_nodes:
            return CBSResult(None, expanded, True, time.perf_counter() - started)
        node = heapq.heappop(frontier)
        expanded += 1
        plan = Plan(node.paths)
        conflicts = detect_conflicts(plan)
        if not conflicts:
            return CBSResult(plan, expanded, False, time.perf_counter() - started)
        conflict = conflicts[0]
        i, j = conflict.robots
        if conflict.kind == "vertex":
            cell = conflict.cells[0]
            branches = [
                (i, node.constraints[i].add_vertex(cell, conflict.t)),
                (j, node.constraints[j].add_vertex(cell, conflict.t)),
            ]
        else:
            a, b = plan.position(i, conflict.t), plan.position(i, conflict.t + 1)
            branches = [
                (i, node.constraints[i].add_edge(a, b, conflict.t + 1)),
                (j, node.constraints[j].add_edge(b, a, conflict.t + 1)),
            ]
        for robot, constraints in branches:
            path = constrained_astar(grid, starts[robot], goals[robot], constraints, distances[robot])
            if path is None:
                continue
            child_paths = node.paths[:robot] + (path,) + node.paths[robot + 1 :]
            child_constraints = node.constraints[:robot] + (constraints,) + node.constraints[robot + 1 :]
            child_plan = Plan(child_paths)
            heapq.heappush(
                frontier,
                _Node(
                    child_plan.sum_of_costs,
                    len(detect_conflicts(child_plan)),
                    next(counter),
                    child_constraints,
                    child_paths,
                ),
            )
    return CBSResult(None, expanded, False, time.perf_counter() - started)


DEFAULT_TIME_LIMIT_S = 30.0


@dataclass
class CBSPipeline(Pipeline):
    """``pipeline=cbs``: the whole plan by Conflict-Based Search, then execution and validation.

    :param time_limit_s: search time per planning call; past it the run fails honestly.
        ``None`` (the default) searches for as long as the run's own ``time_limit_s`` leaves,
        or ``DEFAULT_TIME_LIMIT_S`` in a run without one; a number never exceeds what the run
        leaves either. When the run's limit is what runs out, the run stops as timed out.
    :param max_nodes: constraint-tree nodes per planning call.
    """

    time_limit_s: float | None = None
    max_nodes: int = 200_000
    max_event_replans: int = 5
    name: str = "cbs"

    def plan(self, problem, robots, keep, context, stages, areas, round_name):
        own = DEFAULT_TIME_LIMIT_S if self.time_limit_s is None and context.deadline is None else self.time_limit_s
        left = None if context.deadline is None else max(context.deadline.remaining_s(), 0.0)
        run_limit_binds = left is not None and (own is None or left < own)
        limit = left if run_limit_binds else own
        result = conflict_based_search(problem.grid, list(problem.starts), list(problem.goals), limit, self.max_nodes)
        details = {"planner": "cbs", "expanded_nodes": result.expanded, "timed_out": result.timed_out}
        stages.append(StageReport("cbs", result.wall_time_s, 0, result.plan is not None, details))
        if result.timed_out and run_limit_binds:
            raise TimeLimitReached(context.deadline.limit_s, round_name.replace("stage1", "cbs"))
        if result.plan is None:
            why = f"time limit {limit:g} s" if result.timed_out else "no plan exists"
            return None, f"CBS found no plan ({why}, {result.expanded} nodes)"
        return result.plan, None
