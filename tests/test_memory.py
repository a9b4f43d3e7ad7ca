"""dcte_sb3.memory: a run's peak memory over its whole process tree."""

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from dcte_sb3.memory import PeakMemory, process_tree, tree_memory_mb

pytestmark = pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux's /proc")

HOLD_200_MB = (
    "import sys, numpy; a = numpy.ones(200 * 2**20, dtype=numpy.uint8); print('ready', flush=True); sys.stdin.read()"
)


def test_a_child_process_and_what_it_holds_count():
    before = tree_memory_mb()
    child = subprocess.Popen([sys.executable, "-c", HOLD_200_MB], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        assert child.stdout.readline().strip() == b"ready"
        assert child.pid in process_tree(os.getpid())
        assert tree_memory_mb() - before > 190
    finally:
        child.communicate(b"")
    assert child.pid not in process_tree(os.getpid())


def test_pages_a_forked_child_shares_are_counted_once():
    held = np.ones(300 * 2**20, dtype=np.uint8)  # touched: resident in this process
    before = tree_memory_mb()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child only waits: every page it maps is shared with this process
        os.close(write)
        os.read(read, 1)
        os._exit(0)
    os.close(read)
    try:
        time.sleep(0.2)
        # resident sizes would add the 300 MB again; the proportional sizes split them
        assert tree_memory_mb() - before < 100
    finally:
        os.write(write, b"x")
        os.waitpid(pid, 0)
    del held


def test_the_sampler_keeps_a_peak_that_is_gone_when_it_stops():
    with PeakMemory(interval_s=0.05) as peak:
        baseline = tree_memory_mb()
        held = np.ones(200 * 2**20, dtype=np.uint8)
        time.sleep(0.3)
        del held
        time.sleep(0.1)
    assert peak.peak_mb - baseline > 190
    assert tree_memory_mb() < peak.peak_mb - 150
    # stopped, the figure is the run's: what this process holds afterwards does not count
    stopped_at = peak.peak_mb
    later = np.ones(400 * 2**20, dtype=np.uint8)
    assert peak.peak_mb == stopped_at < tree_memory_mb()
    del later


def test_interval_must_be_positive():
    with pytest.raises(ValueError, match="interval_s must be positive"):
        PeakMemory(interval_s=0)


class VanishingProc:
    """``/proc`` where process 2 is listed as process 1's child but has ended before its own
    ``task`` directory is read, as a worker that exits between two reads."""

    def __init__(self, real):
        self.real = real

    def __truediv__(self, pid):
        return VanishingProcess(pid)


class VanishingProcess:
    def __init__(self, pid):
        self.pid = pid

    def __truediv__(self, name):
        return self

    def glob(self, pattern):
        if self.pid == "2":
            raise FileNotFoundError(f"/proc/{self.pid}/task")
        return [ChildrenFile("2")]


class ChildrenFile:
    def __init__(self, text):
        self.text = text

    def read_text(self):
        return self.text


def test_a_child_that_ends_while_the_tree_is_read_is_no_crash(monkeypatch):
    import dcte_sb3.memory as memory

    monkeypatch.setattr(memory, "PROC", VanishingProc(memory.PROC))
    assert process_tree(1) == [1, 2]
