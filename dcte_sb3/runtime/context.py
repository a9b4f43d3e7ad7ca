"""The context a run hands every stage: its agent config, seed, workers, run directory, cache,
deadline and the trainer of stage 3's attempts."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

from omegaconf import DictConfig

from dcte_sb3.deadline import Deadline
from dcte_sb3.runtime.cache import StageCache
from dcte_sb3.runtime.workers import LocalWorkers, Workers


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
