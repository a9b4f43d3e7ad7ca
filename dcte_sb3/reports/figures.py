"""The report's figures: wall time per pipeline, and for ladders the standard MAPF pair.

A ladder (runs over several robot counts) gets ``success_rate.png`` (success rate against robots)
and ``runtime.png`` (median wall time against robots, log axis), one line per pipeline label and
executor and one panel per map. Refused runs count as unsuccessful and are left out of the
runtime medians (they did not run); timed-out runs count at the time they stopped, which is the
time limit drawn on the runtime panels.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from pathlib import Path

from dcte_sb3.reports.runs import RunRecord

SUCCESS_FIGURE = "success_rate.png"
RUNTIME_FIGURE = "runtime.png"
WALL_TIME_FIGURE = "report.png"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def line_name(run: RunRecord) -> str:
    return run.pipeline if run.executor == "grid" else f"{run.pipeline} ({run.executor})"


def is_ladder(runs: list[RunRecord]) -> bool:
    return len({run.robots for run in runs if run.robots is not None}) > 1


def ladder_series(runs: list[RunRecord]) -> dict[str, dict[str, list[tuple[int, float, float | None]]]]:
    """Per map, per line: ``(robots, success rate, median wall time)`` in robot order."""
    cells: dict[tuple[str, str, int], list[RunRecord]] = defaultdict(list)
    for run in runs:
        if run.robots is not None:
            cells[(run.map, line_name(run), run.robots)].append(run)
    series: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for (map_name, line, robots), members in sorted(cells.items()):
        times = [r.wall_time_s for r in members if r.status != "refused" and r.wall_time_s is not None]
        rate = sum(r.success for r in members) / len(members)
        series[map_name][line].append((robots, rate, statistics.median(times) if times else None))
    return {name: dict(lines) for name, lines in sorted(series.items())}


def _panels(plt, count: int):
    columns = min(count, 3)
    rows = math.ceil(count / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.4 * rows), squeeze=False)
    for extra in axes.ravel()[count:]:
        extra.set_visible(False)
    return figure, axes.ravel()


def plot_ladder(runs: list[RunRecord], out: Path, dpi: int = 100) -> tuple[Path, Path]:
    """Write ``success_rate.png`` and ``runtime.png`` into ``out``."""
    plt = _pyplot()
    series = ladder_series(runs)
    limits = defaultdict(float)
    for run in runs:
        if run.time_limit_s:
            limits[run.map] = max(limits[run.map], float(run.time_limit_s))
    paths = out / SUCCESS_FIGURE, out / RUNTIME_FIGURE
    for path, what in zip(paths, ("success", "runtime")):
        figure, axes = _panels(plt, len(series))
        for axis, (map_name, lines) in zip(axes, series.items()):
            for line, points in lines.items():
                robots = [p[0] for p in points]
                if what == "success":
                    axis.plot(robots, [p[1] for p in points], "o-", label=line)
                else:
                    timed = [(n, t) for n, _, t in points if t is not None]
                    axis.plot([n for n, _ in timed], [t for _, t in timed], "o-", label=line)
            axis.set_title(map_name)
            axis.set_xlabel("robots")
            axis.set_xscale("log", base=2)
            axis.xaxis.set_major_formatter(plt.matplotlib.ticker.ScalarFormatter())
            if what == "success":
                axis.set_ylabel("success rate")
                axis.set_ylim(-0.05, 1.05)
            else:
                axis.set_ylabel("median wall time (s)")
                axis.set_yscale("log")
                if limits.get(map_name):
                    axis.axhline(limits[map_name], color="grey", linestyle="--", linewidth=1, label="time limit")
            axis.grid(True, which="major", alpha=0.3)
        axes[0].legend(fontsize="small")
        figure.tight_layout()
        figure.savefig(path, dpi=dpi)
        plt.close(figure)
    return paths


def plot_wall_times(runs: list[RunRecord], path: Path, dpi: int = 100) -> Path:
    """Wall time of every run that ran, as a box per pipeline label and executor."""
    plt = _pyplot()
    timed = [run for run in runs if run.wall_time_s is not None and run.status != "refused"]
    lines = sorted({line_name(run) for run in timed})
    figure, axis = plt.subplots(figsize=(max(5.0, 1.2 * len(lines) + 2), 4))
    if lines:
        axis.boxplot([[r.wall_time_s for r in timed if line_name(r) == line] for line in lines], tick_labels=lines)
        axis.set_yscale("log")
    axis.set_ylabel("wall time (s)")
    axis.set_title("wall time per pipeline")
    axis.tick_params(axis="x", labelrotation=20)
    figure.tight_layout()
    figure.savefig(path, dpi=dpi)
    plt.close(figure)
    return path
