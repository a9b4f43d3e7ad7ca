import numpy as np
import pytest
import torch as th

from dcte_sb3.world import load_scenario

# One torch thread, as dcte-run and its workers use: tiny networks gain nothing from more, and on
# a 2-core machine extra threads only fight the subprocesses some tests start.
th.set_num_threads(1)


@pytest.fixture
def paper3():
    return load_scenario("paper3")


@pytest.fixture
def open_grid():
    return np.zeros((5, 5), dtype=bool)


def default_sigint() -> None:
    """For a child that a test interrupts with SIGINT: a shell's background job inherits SIGINT
    ignored, and Python then installs no KeyboardInterrupt handler, so restore the default."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
