"""Stage 5 of DCTE: execute the plan. The grid executor steps the grid world itself.

An executor takes the problem, the plan, the obstacle events and the absolute time of the plan's
first step, and returns an :class:`Execution`: what the robots did, and, when new obstacles
block a robot's remaining path (stage 6), where everyone stood when the robots stopped. The
pybullet LIMO tracker plugs in through the same call.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import Path, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.world.grid import Cell
from dcte_sb3.world.scenario import ObstacleEvent

STAGE = "execution"


@dataclass(frozen=True)
class Execution:
    """``executed`` holds the steps the robots took (all of the plan unless interrupted).

    ``applied_events`` are the obstacles that appeared, as ``ObstacleEvent`` at absolute times;
    a cell under a robot at that moment cannot receive an obstacle and is left out.
    ``interrupted_at`` is the plan step at which the robots stopped because new obstacles
    block a robot's remaining path, or ``None``.
    """

    executed: Plan
    reached_goal: tuple[bool, ...]
    collisions: tuple[str, ...]
    applied_events: tuple[ObstacleEvent, ...]
    interrupted_at: int | None
    report: StageReport

    @property
    def success(self) -> bool:
        return self.interrupted_at is None and all(self.reached_goal) and not self.collisions


@dataclass(frozen=True)
class GridExecutor:
    """Steps the plan on the grid, one step for all robots at a time, and checks every move.

    :param name: the executor's label in ``result.json`` and the reports."""

    name: str = "grid"

    def __call__(
        self, problem: PlanningProblem, plan: Plan, events: Sequence[ObstacleEvent], time_offset: int = 0
    ) -> Execution:
        start = time.perf_counter()
        grid = problem.grid.copy()
        pending = sorted((e for e in events if e.t >= time_offset), key=lambda e: e.t)
        applied: list[ObstacleEvent] = []
        collisions: list[str] = []
        interrupted_at = None
        steps = plan.horizon
        for k in range(steps + 1):
            t = time_offset + k
            here = {plan.position(robot, k) for robot in range(plan.n_robots)}
            arriving = [e for e in pending if e.t == t]
            if arriving:
                cells = tuple(cell for e in arriving for cell in e.cells if cell not in here)
                pending = [e for e in pending if e.t != t]
                if cells:
                    grid[tuple(np.array(cells).T)] = True
                    applied.append(ObstacleEvent(t, cells))
                    if any(grid[cell] for path in plan.paths for cell in path[k:]):
                        interrupted_at = k
                        break
            if k == steps:
                break
            for robot in range(plan.n_robots):
                cell = plan.position(robot, k + 1)
                if grid[cell]:
                    collisions.append(f"robot {robot + 1} entered obstacle {list(cell)} at step {t + 1}")
        end = steps if interrupted_at is None else interrupted_at
        executed = Plan(tuple(executed_prefix(path, end) for path in plan.paths))
        for conflict in detect_conflicts(executed):
            i, j = (robot + 1 for robot in conflict.robots)
            collisions.append(f"robots {i} and {j}: {conflict.kind} collision at step {time_offset + conflict.t}")
        reached = tuple(executed.position(r, end) == problem.goals[r] for r in range(plan.n_robots))
        report = StageReport(
            STAGE,
            time.perf_counter() - start,
            # An interruption by new obstacles is not a failure: planning resumes from there.
            success=not collisions and (interrupted_at is not None or all(reached)),
            details={
                "executor": self.name,
                "steps": end,
                "interrupted_at": None if interrupted_at is None else time_offset + interrupted_at,
                "collisions": collisions,
            },
        )
        return Execution(executed, reached, tuple(collisions), tuple(applied), interrupted_at, report)


def executed_prefix(path: Path, end: int) -> Path:
    """The path's cells at steps 0..end (the last cell repeats past the path's end)."""
    cells: list[Cell] = list(path[: end + 1])
    cells += [path[-1]] * (end + 1 - len(cells))
    return tuple(cells)
