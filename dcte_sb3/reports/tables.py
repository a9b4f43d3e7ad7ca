"""The report's rows: one per section (a scenario, or a map) and robot count, pipeline label and
executor, with the figures a MAPF comparison needs, and their Markdown and CSV forms."""

from __future__ import annotations

import csv
import os
import statistics
from collections import defaultdict
from pathlib import Path

from dcte_sb3.reports.runs import STATUSES, RunRecord

#: ``runs.csv``: one row per run.
RUN_COLUMNS = (
    "scenario",
    "map",
    "robots",
    "pipeline",
    "executor",
    "seed",
    "success",
    "timed_out",
    "sum_of_costs",
    "optimal_sum_of_costs",
    "lower_bound",
    "wall_time_s",
    "env_steps",
    "peak_memory_mb",
    "status",
    "run_dir",
    "time_limit_s",
    "failure",
)


def section_of(run: RunRecord, by: str) -> str:
    return run.scenario if by == "scenario" else run.map


def sort_key(row: dict) -> tuple:
    """Sections in name order, robot counts as numbers (3 before 16), then pipelines."""
    robots = row["robots"] if row["robots"] is not None else -1
    return row["section"], robots, row["pipeline"], row["executor"]


def _median(values: list) -> float | None:
    return statistics.median(values) if values else None


def summarise(runs: list[RunRecord], by: str = "scenario") -> list[dict]:
    """One row per (section, robot count, pipeline label, executor); ``by`` is ``scenario``
    (each scenario apart) or ``robots`` (all scenarios of one map with the same robot count)."""
    groups: dict[tuple, list[RunRecord]] = defaultdict(list)
    for run in runs:
        groups[(section_of(run, by), run.robots, run.pipeline, run.executor)].append(run)
    rows = []
    for (section, robots, pipeline, executor), members in groups.items():
        timed = [r.wall_time_s for r in members if r.wall_time_s is not None and r.status != "refused"]
        steps = [r.env_steps for r in members]
        solved = [r for r in members if r.success]
        ratios = [r.cost_ratio for r in solved if r.cost_ratio is not None]
        bound_ratios = [r.lower_bound_ratio for r in solved if r.lower_bound_ratio is not None]
        contacts = [r.contacts for r in members if r.contacts is not None]
        memory = [r.peak_memory_mb for r in members if r.peak_memory_mb is not None]
        rows.append(
            {
                "section": section,
                "pipeline": pipeline,
                "executor": executor,
                "robots": robots,
                "runs": len(members),
                "success_rate": len(solved) / len(members),
                **{status: sum(r.status == status for r in members) for status in STATUSES},
                "wall_time_median_s": _median(timed),
                "wall_time_min_s": min(timed, default=None),
                "wall_time_max_s": max(timed, default=None),
                "env_steps_median": _median(steps),
                "env_steps_min": min(steps),
                "env_steps_max": max(steps),
                "sum_of_costs_median": _median([r.sum_of_costs for r in solved]),
                "with_optimum": len(ratios),
                "at_optimum": sum(ratio == 1.0 for ratio in ratios),
                "cost_ratio_to_optimum_median": _median(ratios),
                "cost_ratio_to_optimum_max": max(ratios, default=None),
                "cost_ratio_to_lower_bound_median": _median(bound_ratios),
                "cost_ratio_to_lower_bound_max": max(bound_ratios, default=None),
                "time_limit_s": max((r.time_limit_s for r in members if r.time_limit_s), default=None),
                "contacts": sum(contacts) if contacts else None,
                "peak_memory_median_mb": _median(memory),
                "peak_memory_max_mb": max(memory, default=None),
            }
        )
    rows.sort(key=sort_key)
    cells = {(row["section"], row["robots"], row["executor"], row["pipeline"]): row for row in rows}
    for row in rows:
        twin = JOINT_DQN_TWINS.get(row["pipeline"])
        joint = None if twin is None else cells.get((row["section"], row["robots"], row["executor"], twin))
        speedup = None
        # failures count at their time, as long as DCTE solved something at all; a joint DQN
        # that only refused (too many joint actions) has no time to compare
        joint_time = None if joint is None else joint["wall_time_median_s"]
        if joint_time is not None and row["success_rate"] > 0 and row["wall_time_median_s"]:
            speedup = joint_time / row["wall_time_median_s"]
        row["joint_dqn_over_dcte_wall_time"] = speedup
    return rows


#: The joint DQN run each DCTE label is timed against: the one under the same stop rule. DCTE with
#: the joint search stops its trainings at the search's optimum, as ``joint_dqn+search`` stops at
#: CBS's; unassisted DCTE and plain ``joint_dqn`` stop on a plateau or their budget. A ``dcte``
#: label from before assists were recorded says neither, and gets no speed-up.
JOINT_DQN_TWINS = {"dcte+search": "joint_dqn+search", "dcte_unassisted": "joint_dqn"}


def _fmt(value, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:,.{digits}f}"
    return f"{value:,}"


def _outcomes(row: dict) -> str:
    """``12 solved, 3 timed out``: how the runs of a row ended."""
    return ", ".join(f"{row[status]} {status.replace('_', ' ')}" for status in STATUSES if row[status])


HEADER = (
    "| pipeline | executor | robots | runs | success | outcomes | wall s median [min, max] "
    "| env steps median [min, max] | SoC median | at optimum | SoC / optimum median [max] "
    "| SoC / lower bound median [max] | joint DQN / DCTE wall time | contacts | peak MB median [max] |"
)


def markdown_row(row: dict) -> str:
    return (
        f"| {row['pipeline']} | {row['executor']} | {_fmt(row['robots'])} | {row['runs']} | "
        f"{row['success_rate']:.0%} | {_outcomes(row)} | "
        f"{_fmt(row['wall_time_median_s'])} [{_fmt(row['wall_time_min_s'])}, {_fmt(row['wall_time_max_s'])}] | "
        f"{_fmt(row['env_steps_median'], 0)} [{_fmt(row['env_steps_min'])}, {_fmt(row['env_steps_max'])}] | "
        f"{_fmt(row['sum_of_costs_median'], 1)} | {row['at_optimum']}/{row['with_optimum']} | "
        f"{_fmt(row['cost_ratio_to_optimum_median'], 3)} [{_fmt(row['cost_ratio_to_optimum_max'], 3)}] | "
        f"{_fmt(row['cost_ratio_to_lower_bound_median'], 3)} [{_fmt(row['cost_ratio_to_lower_bound_max'], 3)}] | "
        f"{_fmt(row['joint_dqn_over_dcte_wall_time'])} | {_fmt(row['contacts'])} | "
        f"{_fmt(row['peak_memory_median_mb'], 0)} [{_fmt(row['peak_memory_max_mb'], 0)}] |"
    )


def markdown(rows: list[dict]) -> str:
    """One table per section, robot counts in numeric order within it."""
    lines = []
    for section in dict.fromkeys(row["section"] for row in rows):
        lines += [f"### {section}", "", HEADER, "|" + "---|" * HEADER.count(" | ") + "---|"]
        lines += [markdown_row(row) for row in rows if row["section"] == section]
        lines.append("")
    return "\n".join(lines)


def run_rows(runs: list[RunRecord], relative_to: Path | None = None) -> list[dict]:
    """``runs.csv``'s rows, in the order of :data:`RUN_COLUMNS`."""
    rows = []
    for run in sorted(runs, key=lambda r: (r.map, r.scenario, r.robots or 0, r.pipeline, r.executor, r.seed or 0)):
        directory = run.directory
        if relative_to is not None:
            directory = Path(os.path.relpath(directory.resolve(), relative_to.resolve()))
        rows.append(
            {
                "scenario": run.scenario,
                "map": run.map,
                "robots": run.robots,
                "pipeline": run.pipeline,
                "executor": run.executor,
                "seed": run.seed,
                "success": run.success,
                "timed_out": run.timed_out,
                "sum_of_costs": run.sum_of_costs,
                "optimal_sum_of_costs": run.optimal_sum_of_costs,
                "lower_bound": run.lower_bound,
                "wall_time_s": run.wall_time_s,
                "env_steps": run.env_steps,
                "peak_memory_mb": run.peak_memory_mb,
                "status": run.status,
                "run_dir": str(directory),
                "time_limit_s": run.time_limit_s,
                "failure": run.failure,
            }
        )
    return rows


def write_csv(rows: list[dict], path: Path, columns: tuple[str, ...] | None = None) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns or rows[0]))
        writer.writeheader()
        writer.writerows(rows)
