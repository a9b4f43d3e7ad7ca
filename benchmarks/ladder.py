"""Run an experiment preset (``conf/experiment/``) as a MAPF ladder, then ``dcte-report`` it.

    python benchmarks/ladder.py movingai_room [--counts 4 8 16 32 64] [--pipelines dcte cbs] [--out DIR] [overrides ...]
    python benchmarks/ladder.py random16      # a preset without --counts runs as one sweep
    python benchmarks/ladder.py smoke         # CI-sized

With ``--counts`` (the default for the ``movingai_*`` presets: 4 8 16 32 64) the preset runs one
robot count at a time, as ``dcte-run -m +experiment=<preset> scenario.num_robots=N
pipeline=<those still in>``, and a pipeline's ladder stops at the first count where its success
rate drops below ``--stop-below`` (50 %). Without it the preset's own sweep runs whole. Runs go one
after another (Hydra's basic launcher), each with the preset's time limit. The report (tables,
``runs.csv``, ``success_rate.png``, ``runtime.png``, ``report.html``) goes to ``DIR/report``; the
script ends with the machine it ran on and the total compute time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path

import yaml

from dcte_sb3.cli.status import EXIT_BAD_INPUT
from dcte_sb3.config import CONF_DIR

LADDER_COUNTS = (4, 8, 16, 32, 64)


def preset_pipelines(preset: str) -> list[str]:
    text = (CONF_DIR / "experiment" / f"{preset}.yaml").read_text()
    return str(yaml.safe_load(text)["hydra"]["sweeper"]["params"]["pipeline"]).split(",")


def sweep(preset: str, out: Path, overrides: list[str]) -> bool:
    """Runs one sweep; ``False`` if dcte-run refused it whole as bad input (its one-line error on
    stderr) before any job started, so that no later count or report can run on it either."""
    command = [sys.executable, "-m", "dcte_sb3.cli.run", "-m", f"+experiment={preset}", f"hydra.sweep.dir={out}"]
    command += overrides
    print("$ dcte-run " + " ".join(command[4:]), flush=True)
    code = subprocess.run(command, stdout=subprocess.DEVNULL).returncode
    return code != EXIT_BAD_INPUT or any(out.rglob(".hydra/overrides.yaml"))


def success_by_pipeline(out: Path) -> dict[str, float]:
    """Success rate per ``pipeline=`` choice over the jobs of one sweep; a job without a result
    (a crash before it could write one) counts as a failure."""
    outcomes: dict[str, list[bool]] = {}
    for overrides in out.rglob(".hydra/overrides.yaml"):
        job = overrides.parent.parent
        choice = next(o.split("=", 1)[1] for o in yaml.safe_load(overrides.read_text()) if o.startswith("pipeline="))
        result = job / "result.json"
        solved = result.is_file() and json.loads(result.read_text())["success"] is True
        outcomes.setdefault(choice, []).append(solved)
    return {choice: sum(runs) / len(runs) for choice, runs in sorted(outcomes.items())}


def cpu_model() -> str:
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor() or "unknown CPU"
    return next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), "unknown CPU")


def machine() -> str:
    return (
        f"{platform.machine()} ({cpu_model()}), {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, torch {version('torch')}, "
        f"stable-baselines3 {version('stable-baselines3')}"
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("preset", help="a file name in conf/experiment/, e.g. movingai_room")
    parser.add_argument("--counts", type=int, nargs="*", default=None, help="robot counts, climbed in order")
    parser.add_argument("--stop-below", type=float, default=0.5, help="success rate that ends a ladder")
    parser.add_argument("--pipelines", nargs="+", default=None, help="pipeline choices (default: the preset's)")
    parser.add_argument("--out", type=Path, default=None, help="default: runs/benchmarks/<preset>")
    parser.add_argument("overrides", nargs="*", help="more Hydra overrides for every run")
    args = parser.parse_intermixed_args(argv)
    # argparse gives --pipelines every word up to the next option, so `--pipelines dcte seed=1`
    # would make `seed=1` a pipeline; a Hydra override (key=value) never names one.
    if args.pipelines is not None:
        args.overrides = [word for word in args.pipelines if "=" in word] + args.overrides
        args.pipelines = [word for word in args.pipelines if "=" not in word]
        if not args.pipelines:
            parser.error("--pipelines needs at least one pipeline name")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    for group, what, names in (
        ("experiment", "experiment preset", [args.preset]),
        ("pipeline", "pipeline", args.pipelines),
    ):
        unknown = [name for name in names or [] if not (CONF_DIR / group / f"{name}.yaml").is_file()]
        if unknown:
            available = ", ".join(sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml")))
            print(f"ladder.py: no {what} {unknown[0]!r} (available: {available})", file=sys.stderr)
            return EXIT_BAD_INPUT
    out = args.out or Path("runs/benchmarks") / args.preset
    counts = args.counts if args.counts is not None else (LADDER_COUNTS if args.preset.startswith("movingai") else [])
    started = time.perf_counter()
    pipelines = args.pipelines or preset_pipelines(args.preset)
    if not counts:
        if not sweep(args.preset, out / "sweep", [f"pipeline={','.join(pipelines)}", *args.overrides]):
            return EXIT_BAD_INPUT
    else:
        climbing = pipelines
        for count in counts:
            if not climbing:
                break
            step = out / f"n{count}"
            overrides = [f"scenario.num_robots={count}", f"pipeline={','.join(climbing)}", *args.overrides]
            if not sweep(args.preset, step, overrides):
                return EXIT_BAD_INPUT
            rates = success_by_pipeline(step)
            print("  " + ", ".join(f"{choice} {rate:.0%}" for choice, rate in rates.items()), flush=True)
            climbing = [choice for choice in climbing if rates.get(choice, 0.0) >= args.stop_below]
    report = [sys.executable, "-m", "dcte_sb3.cli.report", str(out), "--out", str(out / "report"), "--by", "robots"]
    code = subprocess.run(report).returncode
    print(f"\nmachine: {machine()}")
    print(f"total compute time: {time.perf_counter() - started:,.0f} s")
    return code


if __name__ == "__main__":
    sys.exit(main())
