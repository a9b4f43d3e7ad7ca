"""The planning problem every stage works on: a grid and each robot's start and goal."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dcte_sb3.world.grid import Cell
from dcte_sb3.world.scenario import DEFAULT_CELL_SIZE_M, Scenario


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """A grid and each robot's start and goal. Unlike a :class:`Scenario` a robot may already
    stand on its goal, as robots do when new obstacles send the pipeline back to planning."""

    grid: np.ndarray
    starts: tuple[Cell, ...]
    goals: tuple[Cell, ...]
    cell_size_m: float = DEFAULT_CELL_SIZE_M
    base_grid: np.ndarray | None = None
    """The scenario's map before obstacle events (``None``: ``grid``), by which per-map
    artifacts such as a shared stage-1 policy are found again after an event."""

    @property
    def map_grid(self) -> np.ndarray:
        return self.grid if self.base_grid is None else self.base_grid

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> PlanningProblem:
        return cls(scenario.grid, tuple(scenario.starts), tuple(scenario.goals), scenario.cell_size_m)

    @property
    def n_robots(self) -> int:
        return len(self.starts)
