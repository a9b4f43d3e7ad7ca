import numpy as np
import pytest

from dcte_sb3.world import load_scenario


@pytest.fixture
def paper3():
    return load_scenario("paper3")


@pytest.fixture
def open_grid():
    return np.zeros((5, 5), dtype=bool)
