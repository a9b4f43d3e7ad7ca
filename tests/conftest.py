import numpy as np
import pytest
import torch as th

from dcte_sb3.deadline import TimeLimitReached
from dcte_sb3.world import load_scenario

# One torch thread, as dcte-run and its workers use: tiny networks gain nothing from more, and on
# a 2-core machine extra threads only fight the subprocesses some tests start.
th.set_num_threads(1)

# The test processes (make test: pytest-xdist's --dist loadgroup) take each test file whole, as
# --dist loadfile would (the Ray tests one after another, each file's module fixtures built once),
# but for the files named here, whose tests are shared out one by one: the golden windows take
# minutes each.
SHARED_OUT = {"test_golden_plans.py"}


def pytest_configure(config):
    # pytest-xdist declares its marker; without it (pytest -p no:xdist) --strict-markers would refuse it
    config.addinivalue_line("markers", "xdist_group(name): the tests of one test process (pytest-xdist)")


def pytest_collection_modifyitems(items):
    for item in items:
        if item.path.name not in SHARED_OUT:
            item.add_marker(pytest.mark.xdist_group(item.path.name))


@pytest.fixture
def paper3():
    return load_scenario("paper3")


@pytest.fixture
def open_grid():
    return np.zeros((5, 5), dtype=bool)


class CountingDeadline:
    """A run's deadline (``check`` as :class:`~dcte_sb3.deadline.Deadline`'s) that passes once it
    has been checked ``checks`` times: where work checks it, whatever the machine's speed."""

    def __init__(self, checks: int) -> None:
        self.left = checks
        self.checked = 0

    def check(self, where: str) -> None:
        self.checked += 1
        if self.checked > self.left:
            raise TimeLimitReached(1.0, where)


@pytest.fixture
def deadline_after_checks():
    return CountingDeadline


def default_sigint() -> None:
    """For a child that a test interrupts with SIGINT: a shell's background job inherits SIGINT
    ignored, and Python then installs no KeyboardInterrupt handler, so restore the default."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
