"""The default DCTE gives the stored golden plans (tests/golden/plans.py): paper3 seeds 0 to 19
end to end, and stage 3 on every stored window, the same paths, costs and attempt records."""

import importlib.util
from pathlib import Path

import pytest

GOLDEN = Path(__file__).resolve().parent / "golden" / "plans.py"
# the stored windows' files, one test each so that the test processes share them out
WINDOW_FILES = sorted(path.stem for path in (GOLDEN.parents[2] / "benchmarks" / "windows").glob("*.json"))


@pytest.fixture(scope="module")
def golden():
    spec = importlib.util.spec_from_file_location("golden_plans", GOLDEN)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_paper3_seeds_0_to_19_give_the_golden_plans(golden):
    stored = golden.load(golden.PAPER3)
    assert sorted(stored, key=int) == [str(seed) for seed in golden.PAPER3_SEEDS]
    assert golden.differences(stored, golden.paper3_runs()) == []


def test_every_stored_window_has_a_golden_plan(golden):
    stored = golden.load(golden.WINDOWS)
    assert len(stored) == 15
    assert {name.split(": ")[0] for name in stored} == set(WINDOW_FILES)


@pytest.mark.parametrize("window_file", WINDOW_FILES)
def test_stage3_gives_the_golden_plans_on_the_stored_windows(golden, window_file):
    stored = {name: case for name, case in golden.load(golden.WINDOWS).items() if name.startswith(f"{window_file}: ")}
    assert stored
    assert golden.differences(stored, golden.window_replans({window_file})) == []


def test_timings_are_left_out_and_nothing_else(golden):
    record = {"wall_time_s": 1.0, "cost": 9, "attempts": [{"search_time_s": 0.1, "result": "solved"}]}
    record |= {"trained_ahead": [1], "trained_ahead_cancelled_s": 0.4}
    assert golden.untimed(record) == {"cost": 9, "attempts": [{"result": "solved"}]}
    assert golden.differences({"a": {"cost": 9}}, {"a": {"cost": 10}}) == ["a"]
