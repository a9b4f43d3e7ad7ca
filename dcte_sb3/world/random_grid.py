"""Random grid scenarios: the scaling suite's instances, reproducible from their numbers.

Instance ``i`` is one map (``size`` x ``size``, each cell an obstacle with probability ``density``)
whatever the number of robots, and its robots are the first ``num_robots`` of one fixed draw of
starts and goals from the map's largest connected free area: instance i with 8 robots holds the 4
robots of instance i with 4, as a MovingAI scenario file's first N agents do.
"""

from __future__ import annotations

import numpy as np

from dcte_sb3.world.errors import ScenarioError
from dcte_sb3.world.grid import UNREACHABLE, distance_map
from dcte_sb3.world.scenario import Scenario, make_scenario


def largest_free_area(grid: np.ndarray) -> np.ndarray:
    """Bool mask of the largest 4-connected set of free cells (the first found on ties)."""
    unlabelled = ~grid
    best = np.zeros_like(grid)
    while unlabelled.any():
        seed = tuple(int(v) for v in np.argwhere(unlabelled)[0])
        area = distance_map(grid, seed) != UNREACHABLE
        if area.sum() > best.sum():
            best = area
        unlabelled &= ~area
    return best


def random_scenario(
    size: int = 16, density: float = 0.15, num_robots: int = 4, instance: int = 0, name: str | None = None
) -> Scenario:
    """Instance ``instance`` of the random ``size`` x ``size`` suite with ``num_robots`` robots.

    :param size: rows and columns of the map.
    :param density: probability that a cell is an obstacle.
    :param num_robots: how many robots, taken from the instance's fixed draw.
    :param instance: which map and draw (a seed).
    :param name: the scenario's name; by default ``random-<size>-i<instance>-n<num_robots>``.
    """
    source = f"random_scenario(size={size}, density={density}, instance={instance})"
    if size < 2 or not 0.0 <= density < 1.0 or instance < 0:
        raise ScenarioError(f"{source}: need size >= 2, 0 <= density < 1 and instance >= 0")
    grid = np.random.default_rng([instance, 0]).random((size, size)) < density
    cells = np.argwhere(largest_free_area(grid))
    if not 1 <= num_robots <= len(cells):
        raise ScenarioError(f"{source}: num_robots must lie in 1..{len(cells)}, got {num_robots}")
    draw = np.random.default_rng([instance, 1])
    starts = cells[draw.permutation(len(cells))[:num_robots]]
    goals = cells[draw.permutation(len(cells))[:num_robots]]
    robots = [(tuple(map(int, s)), tuple(map(int, g))) for s, g in zip(starts, goals)]
    return make_scenario(
        grid,
        robots,
        name=name or f"random-{size}-i{instance}-n{num_robots}",
        source=source,
        map_name=f"random-{size}-{size}",
    )
