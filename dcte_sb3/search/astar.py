"""Classical single-robot planners: the A* reference for stage 1 and space-time A* for stage 3.

Both are exact: the BFS distance to the goal is the heuristic, so space-time A* returns a path
of least arrival time that respects the reservations, or ``None`` when there is none.
"""

from __future__ import annotations

import heapq

import numpy as np

from dcte_sb3.envs.reservations import FREE, SpaceTimeReservations
from dcte_sb3.plans.plan import Path
from dcte_sb3.world.grid import MOVES, UNREACHABLE, Cell, distance_map


def backtrack(came_from: dict[tuple[Cell, int], tuple[Cell, int] | None], state: tuple[Cell, int]) -> Path:
    """The path of cells that a space-time search's ``came_from`` links lead back from ``state``."""
    cells = []
    step: tuple[Cell, int] | None = state
    while step is not None:
        cells.append(step[0])
        step = came_from[step]
    return tuple(reversed(cells))


def shortest_path(blocked: np.ndarray, start: Cell, goal: Cell, rng: np.random.Generator | None = None) -> Path | None:
    """A shortest 4-connected path, moves tried in action order (up, down, left, right); with
    ``rng``, each step's ties broken at random instead (as learned paths break them)."""
    distances = distance_map(blocked, goal)
    if distances[start] == UNREACHABLE:
        return None
    path = [start]
    while path[-1] != goal:
        row, col = path[-1]
        closer = []
        for d_row, d_col in MOVES[:4]:
            cell = (row + int(d_row), col + int(d_col))
            inside = 0 <= cell[0] < blocked.shape[0] and 0 <= cell[1] < blocked.shape[1]
            if inside and distances[cell] == distances[row, col] - 1:
                closer.append(cell)
        path.append(closer[0] if rng is None else closer[int(rng.integers(len(closer)))])
    return tuple(path)


def space_time_astar(  # noqa: C901 (the search's inner loop, kept in one piece for speed)
    blocked: np.ndarray,
    start: Cell,
    goal: Cell,
    reservations: SpaceTimeReservations | None = None,
    start_time: int = 0,
    max_steps: int | None = None,
) -> Path | None:
    """Least-arrival-time path from ``start`` at ``start_time`` to ``goal``, with waits allowed.

    It avoids every reserved cell (vertex) and every swap with a reserved holder, and it only
    ends on the goal once no reservation falls on the goal later, so the robot can stay there.
    ``max_steps`` bounds the search (default: the reservations' horizon plus the map's size).
    """
    distances = distance_map(blocked, goal)
    if distances[start] == UNREACHABLE:
        return None
    rows, cols = blocked.shape
    horizon = 0 if reservations is None else reservations.horizon
    if max_steps is None:
        max_steps = max(horizon - start_time, 0) + rows * cols
    goal_free_from = start_time
    if reservations is not None:
        held = np.flatnonzero(reservations.holder[:, goal[0], goal[1]] != FREE)
        if held.size and held[-1] == horizon - 1:
            return None  # something parks on the goal for ever
        if held.size:
            goal_free_from = max(start_time, int(held[-1]) + 1)

    def holder(t: int, cell: Cell) -> int:
        if reservations is None:
            return FREE
        return int(reservations.holder[min(t, horizon - 1), cell[0], cell[1]])

    if holder(start_time, start) != FREE:
        return None
    frontier = [(int(distances[start]), 0, start, start_time)]
    came_from: dict[tuple[Cell, int], tuple[Cell, int] | None] = {(start, start_time): None}
    # Past the reservations' horizon nothing changes, so states are deduplicated by cell there.
    settled_late: set[Cell] = set()
    while frontier:
        _, elapsed, cell, t = heapq.heappop(frontier)
        if cell == goal and t >= goal_free_from:
            return backtrack(came_from, (cell, t))
        if elapsed >= max_steps:
            continue
        if t >= horizon:
            if cell in settled_late:
                continue
            settled_late.add(cell)
        for d_row, d_col in MOVES:
            nxt = (cell[0] + int(d_row), cell[1] + int(d_col))
            if not (0 <= nxt[0] < rows and 0 <= nxt[1] < cols) or blocked[nxt]:
                continue
            arriving = holder(t + 1, nxt)
            if arriving != FREE:
                continue
            leaving = holder(t, nxt)
            if nxt != cell and leaving != FREE and leaving == holder(t + 1, cell):
                continue
            key = (nxt, t + 1)
            if key in came_from:
                continue
            came_from[key] = (cell, t)
            heapq.heappush(frontier, (elapsed + 1 + int(distances[nxt]), elapsed + 1, nxt, t + 1))
    return None
