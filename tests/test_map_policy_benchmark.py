"""benchmarks/map_policy.py, issue 43's measure of a map's shared policy: its pairs and its rows."""

import importlib.util
import sys
from pathlib import Path

import numpy as np

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _module():
    sys.path.insert(0, str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location("map_policy", BENCHMARKS / "map_policy.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _GoesRight:
    """A policy that always moves right (action 3): it reaches a goal straight to its right."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.int64(3), state


def test_pairs_are_distinct_cells_of_the_largest_free_area_and_seeded():
    module = _module()
    grid = np.zeros((4, 6), dtype=bool)
    grid[:, 2] = True  # a wall: the left area has 8 cells, the right 12
    grid[0, 0] = False
    pairs = module.random_pairs(grid, 50, seed=3)
    assert pairs == module.random_pairs(grid, 50, seed=3) and pairs != module.random_pairs(grid, 50, seed=4)
    assert all(start != goal and start[1] > 2 and goal[1] > 2 for start, goal in pairs)


def test_a_rollout_that_misses_its_goal_is_not_reached_and_has_no_ratio():
    module = _module()
    grid = np.zeros((3, 4), dtype=bool)
    rows = module.pair_rows(_GoesRight(), grid, {}, [((1, 0), (1, 3)), ((1, 3), (1, 0))])
    assert [row["reached"] for row in rows] == [True, False]
    assert rows[0]["steps"] == rows[0]["shortest"] == 3 and rows[0]["ratio"] == 1.0 and rows[1]["ratio"] == ""
    assert module.summary(rows, {}).startswith("reached 1 of 2 (50.0 %)")
