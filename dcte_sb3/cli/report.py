"""``dcte-report DIR...``: compare pipelines over the ``result.json`` files under some directories.

    dcte-report runs/multirun/2026-12-12_10-00-00-000000 [--out report_dir] [--by robots]

Prints one Markdown table per scenario (a row per pipeline and executor: runs, success rate,
median and range of wall time and env steps, median sum of costs and its ratio to the optimum,
how many times faster than the joint DQN DCTE is, and for ``tracker=pybullet`` runs the contacts
the tracker counted), and writes the same rows as ``report.csv`` plus
``report.png`` (wall time per pipeline; success against robot count) into ``--out`` (default:
the first directory). Exit status 0, or 2 for bad input (no results, or a file that is not one).
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from dcte_sb3.cli.status import quiet_on_broken_pipe

REQUIRED = ("scenario", "pipeline", "seed", "success", "sum_of_costs", "wall_time_s", "env_steps")


class ReportInputError(Exception):
    """A directory or file the report cannot use; the message is the line shown."""


@dataclass(frozen=True)
class Run:
    scenario: str
    pipeline: str
    n_robots: int
    seed: int
    success: bool
    sum_of_costs: int | None
    optimum: int | None
    wall_time_s: float
    env_steps: int
    executor: str = "grid"
    contacts: int | None = None


def load_runs(directories: list[Path]) -> list[Run]:
    runs = []
    for directory in directories:
        if not directory.is_dir():
            raise ReportInputError(f"{directory}: not a directory")
        for path in sorted(directory.rglob("result.json")):
            runs.append(_read(path))
    if not runs:
        raise ReportInputError(f"no result.json under {', '.join(map(str, directories))}")
    return runs


def _read(path: Path) -> Run:
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ReportInputError(f"{path}: not a readable JSON file ({error.__class__.__name__})") from None
    missing = [key for key in REQUIRED if not isinstance(data, dict) or key not in data]
    if missing:
        raise ReportInputError(f"{path}: not a dcte-run result (missing {', '.join(missing)})")
    scenario = data["scenario"]
    if not isinstance(scenario, dict) or "name" not in scenario or "robots" not in scenario:
        raise ReportInputError(f"{path}: not a dcte-run result (scenario has no name or robots)")
    return Run(
        scenario=str(scenario["name"]),
        pipeline=str(data["pipeline"]),
        n_robots=len(scenario["robots"]),
        seed=int(data["seed"]),
        success=bool(data["success"]),
        sum_of_costs=data["sum_of_costs"] if data["success"] else None,
        optimum=data.get("optimal_sum_of_costs"),
        wall_time_s=float(data["wall_time_s"]),
        env_steps=int(data["env_steps"]),
        **_execution(data.get("stages")),
    )


def _execution(stages: object) -> dict:
    """Which executor ran the plan and, for the pybullet tracker, how many contacts it saw."""
    executions = [s for s in stages or [] if isinstance(s, dict) and s.get("name") == "execution"]
    if not executions:
        return {}
    last = executions[-1]
    track = last.get("track")
    contacts = None
    if isinstance(track, dict):
        contacts = int(track.get("robot_robot_contacts", 0)) + int(track.get("robot_obstacle_contacts", 0))
    return {"executor": str(last.get("executor", "grid")), "contacts": contacts}


def summarise(runs: list[Run], by: str = "scenario") -> list[dict]:
    """One row per (scenario, pipeline), or with ``by="robots"`` per (robot count, pipeline)
    over all scenarios with that many robots (for sweeps over random instances)."""
    groups: dict[tuple[str, str, str], list[Run]] = defaultdict(list)
    for run in runs:
        key = run.scenario if by == "scenario" else f"{run.n_robots} robots"
        groups[(key, run.pipeline, run.executor)].append(run)
    rows = []
    for (scenario, pipeline, executor), members in sorted(groups.items()):
        times = [r.wall_time_s for r in members]
        steps = [r.env_steps for r in members]
        costs = [r.sum_of_costs for r in members if r.success]
        ratios = [r.sum_of_costs / r.optimum for r in members if r.success and r.optimum]
        contacts = [r.contacts for r in members if r.contacts is not None]
        rows.append(
            {
                "scenario": scenario,
                "pipeline": pipeline,
                "executor": executor,
                "robots": members[0].n_robots,
                "runs": len(members),
                "success_rate": sum(r.success for r in members) / len(members),
                "wall_time_median_s": statistics.median(times),
                "wall_time_min_s": min(times),
                "wall_time_max_s": max(times),
                "env_steps_median": statistics.median(steps),
                "env_steps_min": min(steps),
                "env_steps_max": max(steps),
                "sum_of_costs_median": statistics.median(costs) if costs else None,
                "cost_ratio_to_optimum_median": statistics.median(ratios) if ratios else None,
                "contacts": sum(contacts) if contacts else None,
            }
        )
    by_scenario = defaultdict(dict)
    for row in rows:
        by_scenario[(row["scenario"], row["executor"])][row["pipeline"]] = row
    for row in rows:
        joint = by_scenario[(row["scenario"], row["executor"])].get("joint_dqn")
        speedup = (
            joint["wall_time_median_s"] / row["wall_time_median_s"] if joint and row["pipeline"] == "dcte" else None
        )
        row["joint_dqn_over_dcte_wall_time"] = speedup
    return rows


def _fmt(value, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:,.{digits}f}"
    return f"{value:,}"


def markdown(rows: list[dict]) -> str:
    lines = []
    for scenario in dict.fromkeys(row["scenario"] for row in rows):
        lines += [
            f"### {scenario}",
            "",
            "| pipeline | executor | robots | runs | success | wall s median [min, max] "
            "| env steps median [min, max] | SoC median | SoC / optimum | joint DQN / DCTE wall time | contacts |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for row in (r for r in rows if r["scenario"] == scenario):
            lines.append(
                f"| {row['pipeline']} | {row['executor']} | {row['robots']} | {row['runs']} | "
                f"{row['success_rate']:.0%} | "
                f"{_fmt(row['wall_time_median_s'])} [{_fmt(row['wall_time_min_s'])}, {_fmt(row['wall_time_max_s'])}] | "
                f"{_fmt(row['env_steps_median'], 0)} [{_fmt(row['env_steps_min'])}, {_fmt(row['env_steps_max'])}] | "
                f"{_fmt(row['sum_of_costs_median'], 1)} | {_fmt(row['cost_ratio_to_optimum_median'], 3)} | "
                f"{_fmt(row['joint_dqn_over_dcte_wall_time'])} | {_fmt(row['contacts'])} |"
            )
        lines.append("")
    return "\n".join(lines)


def write_csv(rows: list[dict], path: Path) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def plot(runs: list[Run], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pipelines = sorted({run.pipeline for run in runs})
    figure, (times_axes, success_axes) = plt.subplots(1, 2, figsize=(10, 4))
    times_axes.boxplot([[r.wall_time_s for r in runs if r.pipeline == p] for p in pipelines], tick_labels=pipelines)
    times_axes.set_yscale("log")
    times_axes.set_ylabel("wall time to a result (s)")
    times_axes.set_title("wall time per pipeline")
    for pipeline in pipelines:
        counts = sorted({r.n_robots for r in runs if r.pipeline == pipeline})
        rates = [
            statistics.fmean(r.success for r in runs if r.pipeline == pipeline and r.n_robots == n) for n in counts
        ]
        success_axes.plot(counts, rates, "o-", label=pipeline)
    success_axes.set_xlabel("robots")
    success_axes.set_ylabel("success rate")
    success_axes.set_ylim(-0.05, 1.05)
    success_axes.set_title("success against robot count")
    success_axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


@quiet_on_broken_pipe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dcte-report", description=__doc__.splitlines()[0])
    parser.add_argument("directories", nargs="+", type=Path, help="directories holding result.json files")
    parser.add_argument("--out", type=Path, default=None, help="where report.csv and report.png go")
    parser.add_argument("--by", choices=["scenario", "robots"], default="scenario", help="what a table groups")
    args = parser.parse_args(argv)
    try:
        runs = load_runs(args.directories)
    except ReportInputError as error:
        print(f"dcte-report: {error}", file=sys.stderr)
        return 2
    rows = summarise(runs, by=args.by)
    print(markdown(rows))
    out = args.out or args.directories[0]
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "report.csv")
    plot(runs, out / "report.png")
    print(f"wrote {out / 'report.csv'} and {out / 'report.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
