"""A run's peak memory: this process and every process it started (workers, Ray's), together.

A run's memory is spread over processes: the run's own, its forked stage workers and, with
``workers=ray``, Ray's. A process's own peak (``ru_maxrss``) says nothing about their sum, and
adding resident sizes counts the pages forked workers share with the run (torch and the
libraries, some hundreds of MB) once per process. :class:`PeakMemory` therefore samples, from a
background thread, the proportional set size (PSS: each shared page split among the processes
that map it) of the whole process tree, and keeps the largest sum. Linux only (``/proc``);
elsewhere it measures nothing and reports ``None``.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

PROC = Path("/proc")


def process_tree(root: int) -> list[int]:
    """``root`` and its descendants that are alive now, read from ``/proc/<pid>/task/*/children``."""
    found, pending = [], [root]
    while pending:
        pid = pending.pop()
        found.append(pid)
        try:
            tasks = list((PROC / str(pid) / "task").glob("*/children"))
        except OSError:  # the process ended between its parent's list and this one
            continue
        for task in tasks:
            try:
                pending += [int(child) for child in task.read_text().split()]
            except OSError:  # the process or thread ended meanwhile
                continue
    return found


def proportional_set_size_kb(pid: int) -> int:
    """``pid``'s PSS in kB (its resident size where the kernel has no ``smaps_rollup``; 0 once
    it has ended)."""
    try:
        rollup = (PROC / str(pid) / "smaps_rollup").read_text()
    except FileNotFoundError:
        return _resident_kb(pid)
    except OSError:
        return 0
    pss = next((line.split()[1] for line in rollup.splitlines() if line.startswith("Pss:")), "0")
    return int(pss)


def _resident_kb(pid: int) -> int:
    try:
        resident_pages = int((PROC / str(pid) / "statm").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return 0
    return resident_pages * os.sysconf("SC_PAGE_SIZE") // 1024


def tree_memory_mb(root: int | None = None) -> float:
    """The summed PSS of ``root`` (this process by default) and its descendants, in MB."""
    return sum(proportional_set_size_kb(pid) for pid in process_tree(root or os.getpid())) / 1024


class PeakMemory:
    """The largest :func:`tree_memory_mb` of this process seen every ``interval_s`` while the
    sampler runs (``with PeakMemory() as peak: ...; peak.peak_mb``); ``None`` without ``/proc``.

    A peak shorter than the interval can be missed; the stages' buffers and networks live for
    a whole training, many seconds at the sizes where memory matters.
    """

    def __init__(self, interval_s: float = 0.5) -> None:
        if interval_s <= 0:
            raise ValueError(f"interval_s must be positive, got {interval_s}")
        self.interval_s = interval_s
        self.available = (PROC / str(os.getpid()) / "task").is_dir()
        self._peak_mb = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def peak_mb(self) -> float | None:
        """The peak so far, with a sample of now while the sampler runs; fixed once stopped."""
        if not self.available:
            return None
        if self._thread is not None:
            self._sample()
        return round(self._peak_mb, 1)

    def _sample(self) -> None:
        now = tree_memory_mb()
        with self._lock:
            self._peak_mb = max(self._peak_mb, now)

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._sample()

    def start(self) -> PeakMemory:
        if self.available and self._thread is None:
            self._sample()
            self._thread = threading.Thread(target=self._run, name="peak-memory", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def __enter__(self) -> PeakMemory:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()
