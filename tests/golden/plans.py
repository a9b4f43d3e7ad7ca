"""Golden plans: what the default DCTE gives today, stored so that a redesign can show it gives
the same (issue 41: stage 3 as a loop over named parts, with the same plans).

Two sets, each made by the same code that checks it (``tests/test_golden_plans.py``):

- ``paper3``: ``dcte-run`` with the default config on paper3, seeds 0 to 19 (one sweep, as a
  user runs it): each run's paths, sum of costs, env steps and stage records.
- ``windows``: stage 3 (``replan_jointly`` with the default ``pipeline/replan=joint_dqn``) once
  on every stored window of ``benchmarks/windows/``, seed 0, with the agent's joint budget cut to
  ``WINDOW_JOINT_TIMESTEPS`` so that the hard windows go through their retries, larger areas,
  robots alone and left-out blockers in seconds: each window's segments, area and attempt records.

Timings, and what depends on them (which attempts a spare worker trained ahead), are left out:
everything else must match exactly. Torch's CPU kernels can differ between CPU models, so the
stored sets name the machine they were made on.

    python tests/golden/plans.py capture   # rewrite the stored sets from the current code
    python tests/golden/plans.py check     # compare (what the test does)
"""

from __future__ import annotations

import json
import platform
import subprocess
import sys
import tempfile
from collections.abc import Collection
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PAPER3 = HERE / "paper3_dcte.json"
WINDOWS = HERE / "windows_stage3.json"
PAPER3_SEEDS = range(20)
WINDOW_JOINT_TIMESTEPS = 4000
#: keys whose values are timings, or depend on them
TIMING_KEYS = ("trained_ahead", "trained_ahead_cancelled_s", "peak_memory_mb")


def untimed(value: Any) -> Any:
    """``value`` without its timings: every key ending in ``_s`` and the ``TIMING_KEYS``."""
    if isinstance(value, dict):
        return {k: untimed(v) for k, v in value.items() if not k.endswith("_s") and k not in TIMING_KEYS}
    if isinstance(value, (list, tuple)):
        return [untimed(v) for v in value]
    return value


def cpu_model() -> str:
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor() or "unknown CPU"
    return next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), "unknown CPU")


def paper3_runs() -> dict[str, Any]:
    """The default DCTE on paper3 over ``PAPER3_SEEDS``, one ``dcte-run`` sweep."""
    with tempfile.TemporaryDirectory() as sweep:
        seeds = ",".join(str(seed) for seed in PAPER3_SEEDS)
        command = [sys.executable, "-m", "dcte_sb3.cli.run", "-m", f"seed={seeds}", f"hydra.sweep.dir={sweep}"]
        command += ["progress_bar=false", "plot=false"]
        subprocess.run(command, check=True, capture_output=True, text=True, cwd=ROOT)
        runs = {}
        for result in Path(sweep).glob("*/result.json"):
            record = json.loads(result.read_text())
            keep = ("label", "success", "paths", "sum_of_costs", "env_steps", "stages", "assists")
            runs[str(record["seed"])] = untimed({key: record[key] for key in keep})
    return dict(sorted(runs.items(), key=lambda item: int(item[0])))


def window_replans(files: Collection[str] | None = None) -> dict[str, Any]:
    """Stage 3's default replanning, once, on every stored window of ``benchmarks/windows/``
    (of the files named by their stems in ``files``, where given: the tests take them apart)."""
    import hydra.utils
    import torch

    from dcte_sb3.config import load_group_config
    from dcte_sb3.plans.conflicts import detect_conflicts
    from dcte_sb3.runtime.context import RunContext

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from stage3_windows import STORED_WINDOWS, stored_windows

    torch.set_num_threads(1)
    agent = load_group_config("agent", "tuned")
    agent.joint_timesteps = WINDOW_JOINT_TIMESTEPS
    replan = hydra.utils.instantiate(load_group_config("pipeline/replan", "joint_dqn"))
    out = {}
    for paths in STORED_WINDOWS.values():
        for path in paths:
            if files is not None and path.stem not in files:
                continue
            for name, problem, plan, group, margin in stored_windows(path):
                torch.manual_seed(0)
                result = replan(problem, plan, group, detect_conflicts(plan), RunContext(agent=agent), margin=margin)
                out[f"{path.stem}: {name}"] = untimed(
                    {
                        "segments": result.segments,
                        "area": {
                            "robots": result.area.robots,
                            "rows": result.area.rows,
                            "cols": result.area.cols,
                            "t": [result.area.t_start, result.area.t_end],
                        },
                        "env_steps": result.report.env_steps,
                        "details": result.report.details,
                    }
                )
    return out


def load(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text())["outputs"]


def capture() -> None:
    for path, outputs in ((PAPER3, paper3_runs()), (WINDOWS, window_replans())):
        stored = {"made_on": cpu_model(), "outputs": json.loads(json.dumps(outputs))}
        path.write_text(json.dumps(stored, indent=1) + "\n")
        print(f"wrote {path.relative_to(ROOT)} ({len(outputs)} cases)")


def differences(stored: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """The cases whose outputs differ, named."""
    now = json.loads(json.dumps(now))  # tuples as lists, as stored
    return [name for name in sorted(set(stored) | set(now)) if stored.get(name) != now.get(name)]


def main(argv: list[str]) -> int:
    if argv[1:] == ["capture"]:
        capture()
        return 0
    if argv[1:] == ["check"]:
        changed = differences(load(PAPER3), paper3_runs()) + differences(load(WINDOWS), window_replans())
        for name in changed:
            print(f"changed: {name}")
        return 1 if changed else 0
    print("usage: python tests/golden/plans.py capture|check", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
