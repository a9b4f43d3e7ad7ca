"""Independent stage work in workers: stage 1's robots, stage 3's groups of a round.

A worker group (``workers=`` in the config) says where that work runs; stage code calls
``context.workers.run(function, jobs, finished, output_dir)`` and does not know which:

* :class:`LocalWorkers` (``workers=local``, the default): forked processes on this machine;
* :class:`~dcte_sb3.runtime.ray_workers.RayWorkers` (``workers=ray``): warm Ray actors, on a local
  Ray or a cluster.

Local workers are forked (cheap: torch is already imported) and run one torch thread each. Results
come back as each job finishes, so an interrupted run keeps the finished ones; an interruption
(Ctrl-C, SIGTERM, the run's time limit) or a dead worker stops the other jobs at once rather
than after them. With ``n_jobs`` 1, or a single job, everything runs in this process.

With ``train_ahead`` (the default), the workers that a batch of jobs leaves idle are spare: a
job may take one for a while (:func:`take_spare_worker`), as stage 3 does to train a group's
next attempt ahead (:mod:`dcte_sb3.runtime.ahead`).
"""

from __future__ import annotations

import multiprocessing
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.sharedctypes import Synchronized
from pathlib import Path
from typing import Protocol, TypeVar

import torch as th

Job = TypeVar("Job")
Result = TypeVar("Result")


# How many of the run's workers have no job (shared by the processes of one run_jobs call);
# None where jobs may not take workers (one job at a time, Ray, train_ahead off).
_spare: Synchronized | None = None


def take_spare_worker() -> bool:
    """Take a spare worker for this process's work, if there is one (give it back after)."""
    spare = _spare
    if spare is None:
        return False
    with _locked(spare):
        if spare.value <= 0:
            return False
        spare.value -= 1
        return True


def give_back_worker() -> None:
    """Give back a worker that :func:`take_spare_worker` took."""
    if _spare is not None:
        _add_spare(_spare, 1)


def _add_spare(spare: Synchronized, count: int) -> None:
    with _locked(spare):
        spare.value += count


@contextmanager
def _locked(spare: Synchronized) -> Iterator[None]:
    """The spare count's lock, with SIGTERM held back while it is held. The lock is a semaphore
    that the run's processes share, and a fork trained ahead ends at SIGTERM with ``os._exit``:
    ended inside, it would leave the lock taken for good, and its trainer waiting for it."""
    held = hasattr(signal, "pthread_sigmask")  # not on Windows, where no fork trains ahead
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM}) if held else None
    try:
        with spare.get_lock():
            yield
    finally:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)


def spare_workers_tracked() -> bool:
    """Whether this process runs jobs that may take spare workers."""
    return _spare is not None


@contextmanager
def _spare_workers(spare: Synchronized | None) -> Iterator[None]:
    global _spare
    before, _spare = _spare, spare
    try:
        yield
    finally:
        _spare = before


def _quiet_worker(spare: Synchronized | None = None) -> None:
    """Workers leave Ctrl-C to the run (it stops them) and end silently when it does: forked,
    they would otherwise inherit its SIGTERM handler and print a traceback each."""
    global _spare
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    th.set_num_threads(1)
    _spare = spare


def run_jobs(
    function: Callable[[Job], Result],
    jobs: Sequence[Job],
    n_jobs: int,
    finished: Callable[[Job, Result], None],
    train_ahead: bool = False,
) -> None:
    """Call ``function(job)`` for every job, ``n_jobs`` at a time, and ``finished(job, result)``
    in this process as each one ends (in completion order; callers sort if order matters).
    ``function`` and the jobs must be picklable. With ``train_ahead``, the workers that have no
    job are spare (:func:`take_spare_worker`)."""
    context = multiprocessing.get_context("fork")
    spare = context.Value("i", 0) if train_ahead and n_jobs > 1 else None
    if n_jobs <= 1 or len(jobs) <= 1:
        if spare is not None:
            spare.value = n_jobs - 1
        with _spare_workers(spare):
            for job in jobs:
                finished(job, function(job))
        return
    # A process's first torch optimizer imports torch._dynamo (about a second): import it here,
    # once, so that forked workers inherit it instead of each paying for it.
    import torch._dynamo  # noqa: F401

    max_workers = min(n_jobs, len(jobs))
    if spare is not None:
        spare.value = n_jobs - max_workers
    pool = ProcessPoolExecutor(
        max_workers=max_workers, mp_context=context, initializer=_quiet_worker, initargs=(spare,)
    )
    try:
        futures = {pool.submit(function, job): job for job in jobs}
        for done, future in enumerate(as_completed(futures), start=1):
            if spare is not None and len(jobs) - done < max_workers:
                # the job's worker finds none left to take
                _add_spare(spare, 1)
            finished(futures[future], future.result())
    except BaseException:
        for child in multiprocessing.active_children():
            child.terminate()
        raise
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def worker_node() -> str | None:
    """The Ray node this process runs on when it is an actor of ``workers=ray``'s pool (a
    stage report records it); ``None`` elsewhere: this process, forked local workers."""
    ray = sys.modules.get("ray")  # never imported here: a run without Ray has none
    if ray is None or not ray.is_initialized():
        return None
    context = ray.get_runtime_context()
    return context.get_node_id() if context.get_actor_id() is not None else None


class WorkersLost(RuntimeError):
    """A job's process was lost, not failed (a Ray node died, a worker crashed): the run stops
    as an interrupted one, resumable from its finished stages."""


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
    """Stage work in ``n_jobs`` forked processes on this machine (``workers=local``).

    ``train_ahead``: while a job runs and another worker has none, stage 3 may train the
    group's next attempt ahead on it, presuming that the attempt in training learns no plan
    (:mod:`dcte_sb3.runtime.ahead`). The plans are the same either way; only the wall time
    changes (Linux only: elsewhere it has no effect).

    :param n_jobs: worker processes (the run's ``n_jobs``), each with one torch thread.
    :param train_ahead: train stage 3's next attempt ahead on an idle worker, as above.
    :param name: the workers' label in ``result.json``."""

    n_jobs: int = 1
    train_ahead: bool = True
    name: str = "local"

    def __post_init__(self) -> None:
        if int(self.n_jobs) < 1:
            raise ValueError(f"n_jobs must be at least 1, got {self.n_jobs}")
        if not isinstance(self.train_ahead, bool):
            raise ValueError(f"train_ahead must be true or false, got {self.train_ahead!r}")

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
        run_jobs(function, jobs, int(self.n_jobs), finished, train_ahead=bool(self.train_ahead))

    def close(self) -> None:
        pass
