"""Independent stage work in workers: stage 1's robots, stage 3's groups of a round.

A worker group (``workers=`` in the config) says where that work runs; stage code calls
``context.workers.run(function, jobs, finished, output_dir)`` and does not know which:

* :class:`LocalWorkers` (``workers=local``, the default): forked processes on this machine;
* :class:`~dcte_sb3.pipeline.ray_workers.RayWorkers` (``workers=ray``): Ray tasks, on a local
  Ray or a cluster.

Local workers are forked (cheap: torch is already imported) and run one torch thread each. Results
come back as each job finishes, so an interrupted run keeps the finished ones; an interruption
(Ctrl-C, SIGTERM, the run's time limit) or a dead worker stops the other jobs at once rather
than after them. With ``n_jobs`` 1, or a single job, everything runs in this process.
"""

from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, TypeVar

import torch as th

Job = TypeVar("Job")
Result = TypeVar("Result")


def _quiet_worker() -> None:
    """Workers leave Ctrl-C to the run (it stops them) and end silently when it does: forked,
    they would otherwise inherit its SIGTERM handler and print a traceback each."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    th.set_num_threads(1)


def run_jobs(
    function: Callable[[Job], Result],
    jobs: Sequence[Job],
    n_jobs: int,
    finished: Callable[[Job, Result], None],
) -> None:
    """Call ``function(job)`` for every job, ``n_jobs`` at a time, and ``finished(job, result)``
    in this process as each one ends (in completion order; callers sort if order matters).
    ``function`` and the jobs must be picklable."""
    if n_jobs <= 1 or len(jobs) <= 1:
        for job in jobs:
            finished(job, function(job))
        return
    # A process's first torch optimizer imports torch._dynamo (about a second): import it here,
    # once, so that forked workers inherit it instead of each paying for it.
    import torch._dynamo  # noqa: F401

    pool = ProcessPoolExecutor(
        max_workers=min(n_jobs, len(jobs)), mp_context=multiprocessing.get_context("fork"), initializer=_quiet_worker
    )
    try:
        futures = {pool.submit(function, job): job for job in jobs}
        for future in as_completed(futures):
            finished(futures[future], future.result())
    except BaseException:
        for child in multiprocessing.active_children():
            child.terminate()
        raise
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


class Workers(Protocol):
    """Where a run's independent stage work goes."""

    name: str

    @property
    def runs_in_process(self) -> bool:
        """Whether jobs run one by one in this process (where progress bars can show)."""

    def run(
        self,
        function: Callable[[Job], Result],
        jobs: Sequence[Job],
        finished: Callable[[Job, Result], None],
        output_dir: Path | None = None,
    ) -> None:
        """Call ``function(job)`` for every job and ``finished(job, result)`` here as each ends.
        What the jobs write under ``output_dir`` (models, TensorBoard files) must be there after."""

    def close(self) -> None:
        """Release what the group holds (processes, a Ray connection)."""


@dataclass(frozen=True)
class LocalWorkers:
    """Stage work in ``n_jobs`` forked processes on this machine (``workers=local``)."""

    n_jobs: int = 1
    name: str = "local"

    def __post_init__(self) -> None:
        if int(self.n_jobs) < 1:
            raise ValueError(f"n_jobs must be at least 1, got {self.n_jobs}")

    @property
    def runs_in_process(self) -> bool:
        return int(self.n_jobs) == 1

    def run(
        self,
        function: Callable[[Job], Result],
        jobs: Sequence[Job],
        finished: Callable[[Job, Result], None],
        output_dir: Path | None = None,
    ) -> None:
        # Forked workers share this machine's file system: what they write is already in place.
        run_jobs(function, jobs, int(self.n_jobs), finished)

    def close(self) -> None:
        pass
