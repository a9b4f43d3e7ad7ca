"""Generated maps of the three families the benchmarks use, from a seed: rooms, mazes and random
obstacles. What the pretrained joint resolver trains on (:mod:`dcte_sb3.pretrain.windows`), on
maps that are not the benchmarks' own.

* :func:`room_map`: square rooms of ``room`` x ``room`` cells behind one-cell walls, every wall
  between two neighbouring rooms with one door, some with two (as MovingAI's room maps);
* :func:`maze_map`: a perfect maze (one way between any two cells) of corridors ``corridor``
  cells wide behind one-cell walls, carved depth first (as MovingAI's maze maps);
* :func:`random_map`: each cell an obstacle with probability ``density`` (as the random suites).
"""

from __future__ import annotations

import numpy as np


def room_map(size: int, room: int, rng: np.random.Generator, second_door: float = 0.3) -> np.ndarray:
    """A ``size`` x ``size`` map of ``room`` x ``room`` rooms (``True``: obstacle)."""
    if room < 1 or size < room + 2:
        raise ValueError(f"room_map needs room >= 1 and size >= room + 2, got size {size}, room {room}")
    grid = np.zeros((size, size), dtype=bool)
    walls = np.arange(room, size - 1, room + 1)  # none on the map's last row or column
    grid[walls, :] = True
    grid[:, walls] = True
    starts = np.arange(0, size, room + 1)  # each room's first row (or column)
    for wall in walls:
        for first in starts:
            span = np.arange(first, min(first + room, size))
            for _ in range(1 + int(rng.random() < second_door)):
                door = int(rng.choice(span))
                grid[wall, door] = False  # a door in the horizontal wall
            for _ in range(1 + int(rng.random() < second_door)):
                door = int(rng.choice(span))
                grid[door, wall] = False  # and one in the vertical wall
    return grid


def maze_map(size: int, corridor: int, rng: np.random.Generator) -> np.ndarray:
    """A ``size`` x ``size`` perfect maze of corridors ``corridor`` cells wide (``True``: obstacle)."""
    step = corridor + 1
    cells = (size + 1) // step
    if corridor < 1 or cells < 2:
        raise ValueError(f"maze_map needs corridor >= 1 and size >= 2 * (corridor + 1) - 1, got {size}, {corridor}")
    grid = np.ones((size, size), dtype=bool)

    def carve(row: int, col: int) -> None:
        grid[row * step : row * step + corridor, col * step : col * step + corridor] = False

    seen = np.zeros((cells, cells), dtype=bool)
    stack = [(int(rng.integers(cells)), int(rng.integers(cells)))]
    seen[stack[0]] = True
    carve(*stack[0])
    while stack:
        row, col = stack[-1]
        unseen = [
            (row + dr, col + dc)
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
            if 0 <= row + dr < cells and 0 <= col + dc < cells and not seen[row + dr, col + dc]
        ]
        if not unseen:
            stack.pop()
            continue
        nxt = unseen[int(rng.integers(len(unseen)))]
        seen[nxt] = True
        carve(*nxt)
        # the wall between the two cells: the cells' span along the wall, the wall's one row or column
        top, left = min(row, nxt[0]) * step, min(col, nxt[1]) * step
        if nxt[0] != row:
            grid[top + corridor, left : left + corridor] = False
        else:
            grid[top : top + corridor, left + corridor] = False
        stack.append(nxt)
    return grid


def random_map(size: int, density: float, rng: np.random.Generator) -> np.ndarray:
    """A ``size`` x ``size`` map, each cell an obstacle with probability ``density``."""
    if size < 2 or not 0.0 <= density < 1.0:
        raise ValueError(f"random_map needs size >= 2 and 0 <= density < 1, got {size}, {density}")
    return rng.random((size, size)) < density
