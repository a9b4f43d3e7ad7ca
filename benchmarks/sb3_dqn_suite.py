"""SB3's own DQN tests with PERDQN in place of DQN: is PERDQN a drop-in wherever DQN works?

    python benchmarks/sb3_dqn_suite.py [--out runs/sb3_dqn_suite] [pytest arguments ...]

Downloads the source distribution of the installed stable-baselines3 (its ``tests/`` ship inside)
with ``pip download --no-binary :all:``, adds a ``conftest.py`` that makes
``stable_baselines3.DQN`` (and ``stable_baselines3.dqn.DQN``) PERDQN before any test module
imports it, and runs ``pytest -k "DQN or dqn"`` on the suite, leaving out the modules that need
Atari ROMs or pandas (``DESELECTED_MODULES``). Prints pytest's summary and exits with its status.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tarfile
from importlib.metadata import version
from pathlib import Path

#: Modules whose DQN tests need what the package does not install (Atari ROMs, pandas).
DESELECTED_MODULES = ("test_logger.py", "test_monitor.py", "test_utils.py", "test_vec_monitor.py")

CONFTEST = '''"""Swap SB3's DQN for dcte_sb3's PERDQN before the tests import it."""

import stable_baselines3
import stable_baselines3.dqn

from dcte_sb3 import PERDQN

stable_baselines3.DQN = PERDQN
stable_baselines3.dqn.DQN = PERDQN
'''

# Collected with the rest: shows that the test modules got PERDQN under the name DQN.
SWAP_TEST = """from stable_baselines3 import DQN


def test_dqn_is_perdqn():
    from dcte_sb3 import PERDQN

    assert DQN is PERDQN
"""


def fetch_tests(out: Path) -> Path:
    installed = version("stable-baselines3")
    source = out / f"stable_baselines3-{installed}"
    if not (source / "tests").is_dir():
        out.mkdir(parents=True, exist_ok=True)
        command = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", "--no-binary", ":all:"]
        subprocess.run([*command, "-d", str(out), f"stable-baselines3=={installed}"], check=True)
        with tarfile.open(next(out.glob(f"stable_baselines3-{installed}.tar.gz"))) as archive:
            archive.extractall(out, filter="data")
    (source / "tests" / "conftest.py").write_text(CONFTEST)
    (source / "tests" / "test_zz_dqn_is_perdqn.py").write_text(SWAP_TEST)
    return source


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/sb3_dqn_suite"))
    args, pytest_args = parser.parse_known_args()
    source = fetch_tests(args.out)
    ignored = [f"--ignore=tests/{name}" for name in DESELECTED_MODULES]
    command = [sys.executable, "-m", "pytest", "tests", "-q", "-p", "no:cacheprovider", "-k", "DQN or dqn"]
    print("$ (in " + str(source) + ") " + " ".join(command[2:] + ignored + pytest_args), flush=True)
    return subprocess.run([*command, *ignored, *pytest_args], cwd=source).returncode


if __name__ == "__main__":
    sys.exit(main())
