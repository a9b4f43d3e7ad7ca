"""DCTE against the plain joint DQN and CBS, as ``dcte-run`` sweeps summarised by ``dcte-report``.

    python benchmarks/compare.py paper3   [--seeds 20]
    python benchmarks/compare.py scaling  [--robots 2 4 6 8] [--instances 5] [--seeds 3]
    python benchmarks/compare.py room     [--robots 4 6 8] [--seeds 3]
    python benchmarks/compare.py smoke    # CI-sized: tiny budgets, 2 robots, 1 seed

Each suite writes its sweeps under ``--out`` (default ``runs/benchmarks/<suite>``) and prints the
``dcte-report`` tables. Runs go one after another (Hydra's basic launcher), so wall times are not
disturbed by each other. ``pipeline=joint_dqn`` refuses more than 5 robots (5**n joint actions);
such runs are listed as refused, not as failures.

Targets (issue 5): on paper3, DCTE at least 5x faster than joint DQN in median wall time to a
validated plan (the paper: 1.54x) and within 5 % of CBS's sum of costs; on the random grids,
DCTE succeeds in at least 90 % at N = 8 and its wall time grows about linearly in N.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from dcte_sb3.cli.report import load_runs, markdown, summarise
from dcte_sb3.world import ScenarioError, make_scenario

PIPELINES = "dcte,joint_dqn,cbs"


def random_scenario(path: Path, size: int, density: float, n_robots: int, seed: int) -> Path:
    """A random size x size grid with ``density`` obstacles and ``n_robots`` valid robots."""
    rng = np.random.default_rng(seed)
    for _ in range(1000):
        grid = rng.random((size, size)) < density
        free = np.argwhere(~grid)
        picks = free[rng.choice(len(free), size=2 * n_robots, replace=False)]
        robots = [(tuple(map(int, picks[i])), tuple(map(int, picks[n_robots + i]))) for i in range(n_robots)]
        try:
            make_scenario(grid, robots)
        except ScenarioError:
            continue
        rows = ["".join("@" if cell else "." for cell in row) for row in grid]
        name = f"random{size}_n{n_robots}_i{seed}"
        data = {
            "name": name,
            "map": "\n".join(rows),
            "robots": [{"start": list(s), "goal": list(g)} for s, g in robots],
        }
        path.mkdir(parents=True, exist_ok=True)
        target = path / f"{name}.yaml"
        target.write_text(yaml.safe_dump(data, sort_keys=False))
        return target
    raise RuntimeError(f"no valid random scenario for {n_robots} robots at density {density}")


def sweep(out: Path, overrides: list[str]) -> int:
    command = [
        sys.executable,
        "-m",
        "dcte_sb3.cli.run",
        "-m",
        f"hydra.sweep.dir={out}",
        "progress_bar=false",
        "plot=false",
        *overrides,
    ]
    print("$", " ".join(command[2:]), flush=True)
    return subprocess.run(command, stdout=subprocess.DEVNULL).returncode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suite", choices=["paper3", "scaling", "room", "smoke"])
    parser.add_argument("--seeds", type=int, default=None)
    parser.add_argument("--robots", type=int, nargs="+", default=None)
    parser.add_argument("--instances", type=int, default=5)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path("runs/benchmarks") / args.suite
    seeds = ",".join(str(s) for s in range(args.seeds or {"paper3": 20, "smoke": 1}.get(args.suite, 3)))
    if args.suite == "paper3":
        sweep(out / "paper3", [f"pipeline={PIPELINES}", f"seed={seeds}", "scenario=paper3"])
    elif args.suite == "room":
        for n in args.robots or [4, 6, 8]:
            pipelines = PIPELINES if n <= 5 else "dcte,cbs"
            sweep(
                out / f"n{n}", [f"pipeline={pipelines}", f"seed={seeds}", "scenario=room", f"scenario.num_robots={n}"]
            )
    else:
        smoke = args.suite == "smoke"
        robots = [2] if smoke else (args.robots or [2, 4, 6, 8])
        instances = 1 if smoke else args.instances
        tiny = {
            "dcte": ["agent.single_robot_timesteps=2000", "agent.joint_timesteps=2000"],
            "joint_dqn": ["pipeline.timesteps_per_robot=1000"],
            "cbs": [],
        }
        for n in robots:
            files = [random_scenario(out / "scenarios", 8 if smoke else 16, 0.15, n, i) for i in range(instances)]
            for pipeline in PIPELINES.split(",") if n <= 5 else ["dcte", "cbs"]:
                budget = tiny[pipeline] if smoke else []
                paths = ",".join(map(str, files))
                sweep(
                    out / f"n{n}_{pipeline}",
                    [f"pipeline={pipeline}", f"seed={seeds}", f"scenario.path={paths}", *budget],
                )
    runs = load_runs([out])
    print(markdown(summarise(runs, by="scenario" if args.suite == "paper3" else "robots")))


if __name__ == "__main__":
    main()
