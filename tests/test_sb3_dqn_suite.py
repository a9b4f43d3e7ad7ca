"""SB3's own DQN tests, from the installed version's source distribution, with PERDQN in DQN's place
(benchmarks/sb3_dqn_suite.py). The download is cached under runs/sb3_dqn_suite/."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load_suite():
    spec = importlib.util.spec_from_file_location("sb3_dqn_suite", ROOT / "benchmarks" / "sb3_dqn_suite.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_sb3s_own_dqn_tests_pass_with_perdqn_as_dqn():
    suite = load_suite()
    try:
        source = suite.fetch_tests(ROOT / "runs" / "sb3_dqn_suite")
    except (subprocess.CalledProcessError, OSError, StopIteration) as error:
        pytest.skip(f"the registry could not be reached for SB3's source distribution: {error}")
    ignored = [f"--ignore=tests/{name}" for name in suite.DESELECTED_MODULES]
    command = [sys.executable, "-m", "pytest", "tests", "-q", "-p", "no:cacheprovider", "-k", "DQN or dqn", *ignored]
    completed = subprocess.run(command, cwd=source, capture_output=True, text=True, timeout=900)
    summary = completed.stdout.strip().splitlines()[-1]
    assert completed.returncode == 0, completed.stdout[-3000:]
    assert "passed" in summary and "failed" not in summary and "error" not in summary, summary
