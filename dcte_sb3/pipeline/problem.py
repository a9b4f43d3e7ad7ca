"""The planning problem every stage works on, and the context a run gives them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

import numpy as np
from omegaconf import DictConfig

from dcte_sb3.deadline import Deadline
from dcte_sb3.pipeline.cache import StageCache
from dcte_sb3.pipeline.workers import LocalWorkers, Workers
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


@dataclass(frozen=True)
class RunContext:
    """What a run hands every stage: the agent config, seed, its workers, where to write, the
    cache of finished stage outputs (``None``: compute everything), and the run's deadline
    (``None``: no time limit), which stages check at their safe points."""

    agent: DictConfig
    seed: int = 0
    workers: Workers = field(default_factory=LocalWorkers)
    run_dir: FilePath | None = None
    progress_bar: bool = False
    cache: StageCache | None = None
    deadline: Deadline | None = None
    #: what trains stage 3's attempts, with :func:`~dcte_sb3.rl.training.train_on_grid`'s
    #: arguments (``None``: that function); a test gives a fake one instead of patching it
    trainer: Callable[..., Any] | None = None

    def check_deadline(self, where: str) -> None:
        if self.deadline is not None:
            self.deadline.check(where)

    @property
    def tensorboard_dir(self) -> str | None:
        return None if self.run_dir is None else str(self.run_dir / "tensorboard")

    @property
    def models_dir(self) -> FilePath | None:
        return None if self.run_dir is None else self.run_dir / "models"
