"""The check a robot makes before each move: a LiDAR beam toward its next cell, and the map."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from dcte_sb3.tracker.limo import BODY_RADIUS_M, Limo
from dcte_sb3.world.grid import Cell

LIDAR_HEIGHT_M = 0.15
LIDAR_OFFSET_M = BODY_RADIUS_M + 0.02


def blocked_ways(
    client,
    robots: Sequence[Limo],
    obstacles: dict[int, Cell],
    blocked: np.ndarray,
    centre: Callable[[Cell], tuple[float, float]],
    here: tuple[Cell, ...],
    targets: tuple[Cell, ...],
) -> list[tuple[int, str]]:
    """Robots about to move whose next cell is blocked, and what saw it (``lidar`` or ``map``)."""
    found = []
    for r, (cell, target) in enumerate(zip(here, targets)):
        if cell == target:
            continue
        x, y, _ = robots[r].pose()
        tx, ty = centre(target)
        # The LIMO LiDAR scans all round; the beam toward the next cell starts just outside
        # the robot's own body, which a ray from inside would hit first.
        distance = math.hypot(tx - x, ty - y)
        lead = min(1.0, LIDAR_OFFSET_M / distance) if distance > 0 else 0.0
        origin = [x + (tx - x) * lead, y + (ty - y) * lead, LIDAR_HEIGHT_M]
        hit = client.rayTest(origin, [tx, ty, LIDAR_HEIGHT_M])[0][0]
        if hit in obstacles:
            found.append((r, "lidar"))
        elif blocked[target]:
            found.append((r, "map"))
    return found
