"""Grid geometry shared by the scenarios, the environments and the planners.

A grid is a 2-D bool array, ``True`` = obstacle; a cell is ``(row, col)`` with row 0 at the top.
Moves are 4-connected, and the action numbering is the one both environments use.
"""

from __future__ import annotations

import numpy as np

Cell = tuple[int, int]

#: Row/column offset of each action: 0 up, 1 down, 2 left, 3 right, 4 stop.
MOVES = np.array([(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)], dtype=np.int64)
ACTION_NAMES = ("up", "down", "left", "right", "stop")
STOP = 4

UNREACHABLE = -1


def as_grid(grid: object) -> np.ndarray:
    """Return ``grid`` as a 2-D bool array (a copy), or raise ``ValueError``."""
    array = np.array(grid, dtype=bool)
    if array.ndim != 2 or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(f"a grid must be a non-empty 2-D array, got shape {array.shape}")
    return array


def in_bounds(shape: tuple[int, int], cell: Cell) -> bool:
    return 0 <= cell[0] < shape[0] and 0 <= cell[1] < shape[1]


def dilate(mask: np.ndarray) -> np.ndarray:
    """``mask`` grown by one cell in the four move directions."""
    grown = mask.copy()
    grown[1:, :] |= mask[:-1, :]
    grown[:-1, :] |= mask[1:, :]
    grown[:, 1:] |= mask[:, :-1]
    grown[:, :-1] |= mask[:, 1:]
    return grown


def distance_map(blocked: np.ndarray, source: Cell) -> np.ndarray:
    """Shortest 4-connected path length from ``source`` to every cell (``UNREACHABLE`` = -1).

    A breadth-first wavefront done with whole-array shifts: one numpy pass per distance ring
    instead of one Python step per cell, so a 32x32 map costs a few dozen array operations.
    """
    free = ~np.asarray(blocked, dtype=bool)
    dist = np.full(free.shape, UNREACHABLE, dtype=np.int64)
    if not free[source]:
        return dist
    frontier = np.zeros_like(free)
    frontier[source] = True
    reached = frontier.copy()
    level = 0
    while frontier.any():
        dist[frontier] = level
        frontier = dilate(frontier) & free & ~reached
        reached |= frontier
        level += 1
    return dist


def grid_to_rows(grid: np.ndarray, obstacle: str = "@", free: str = ".") -> list[str]:
    """Render a grid as the row strings of the scenario format."""
    return ["".join(obstacle if cell else free for cell in row) for row in np.asarray(grid)]
