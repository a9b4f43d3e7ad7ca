"""CBS's low level: a space-time A* for one robot under vertex and edge constraints.

Costs follow the toolkit's convention: a robot's cost is the step at which it last arrives at
its goal, and it then stays there, so a later vertex constraint on its goal makes it arrive
after that step.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from dcte_sb3.plans.plan import Path
from dcte_sb3.search.astar import backtrack
from dcte_sb3.world.grid import MOVES, UNREACHABLE, Cell


@dataclass(frozen=True)
class Constraints:
    """One robot's constraints: no ``cell`` at step ``t`` (vertex), no move ``a -> b`` into step ``t`` (edge)."""

    vertex: frozenset[tuple[Cell, int]] = frozenset()
    edge: frozenset[tuple[Cell, Cell, int]] = frozenset()

    def add_vertex(self, cell: Cell, t: int) -> Constraints:
        return Constraints(self.vertex | {(cell, t)}, self.edge)

    def add_edge(self, a: Cell, b: Cell, t: int) -> Constraints:
        return Constraints(self.vertex, self.edge | {(a, b, t)})


def constrained_astar(
    grid: np.ndarray, start: Cell, goal: Cell, constraints: Constraints, distances: np.ndarray
) -> Path | None:
    """The least-arrival-time path under ``constraints`` (waits allowed), or ``None``."""
    if distances[start] == UNREACHABLE or (start, 0) in constraints.vertex:
        return None
    last_goal_constraint = max((t for cell, t in constraints.vertex if cell == goal), default=-1)
    horizon = max([t for _, t in constraints.vertex] + [t for *_, t in constraints.edge] + [0])
    limit = horizon + grid.size
    rows, cols = grid.shape
    frontier = [(int(distances[start]), 0, start)]
    came_from: dict[tuple[Cell, int], tuple[Cell, int] | None] = {(start, 0): None}
    settled_late: set[Cell] = set()
    while frontier:
        _, t, cell = heapq.heappop(frontier)
        if cell == goal and t > last_goal_constraint:
            return backtrack(came_from, (cell, t))
        if t >= limit:
            continue
        if t > horizon:
            # Past every constraint nothing depends on the clock: expand each cell once.
            if cell in settled_late:
                continue
            settled_late.add(cell)
        for d_row, d_col in MOVES:
            nxt = (cell[0] + int(d_row), cell[1] + int(d_col))
            if not (0 <= nxt[0] < rows and 0 <= nxt[1] < cols) or grid[nxt]:
                continue
            if (nxt, t + 1) in constraints.vertex or (cell, nxt, t + 1) in constraints.edge:
                continue
            if (nxt, t + 1) in came_from:
                continue
            came_from[(nxt, t + 1)] = (cell, t)
            heapq.heappush(frontier, (t + 1 + int(distances[nxt]), t + 1, nxt))
    return None
