"""Where solved runs' sums of costs go above the lower bound (the robots' shortest paths).

    python benchmarks/plan_excess.py RUNS_DIR [RUNS_DIR ...]

Reads every ``result.json`` under the given directories (single runs, sweeps, ladders). For each
solved run, the plan's sum of costs minus its lower bound (``excess``) is split by robot into:

* ``stage 1``: its stage-1 path's steps beyond its shortest path (from the run's resume cache;
  ``-`` when the run has none);
* ``aside``: the steps from its first arrival on its goal to its last, that is the robot stepping
  off its goal (to let another pass) and coming back: its cost is its last arrival;
* ``waits`` and ``moves``: the stops, and the moves beyond its shortest path, before its first
  arrival.

``aside + waits + moves`` is the excess. One row per run, then one per directory with the sums.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np

from dcte_sb3.world.grid import distance_map


def stage1_lengths(run_dir: Path) -> dict[int, int]:
    """Steps of each robot's stage-1 path (0-based robot), from the run's resume cache."""
    lengths = {}
    for entry in (run_dir / "cache").glob("stage1_robot*.json"):
        robot = int(re.match(r"stage1_robot(\d+)_", entry.name).group(1)) - 1
        lengths[robot] = len(json.loads(entry.read_text())["path"]) - 1
    return lengths


def split_excess(result: dict, stage1: dict[int, int]) -> dict[str, int | None]:
    """The run's excess over its lower bound, and its parts (see the module docstring)."""
    grid = np.array([[cell != "." for cell in row] for row in result["scenario"]["map"]])
    parts = {"stage 1": 0 if stage1 else None, "aside": 0, "waits": 0, "moves": 0}
    for robot, (spec, path) in enumerate(zip(result["scenario"]["robots"], result["paths"])):
        goal = tuple(spec["goal"])
        shortest = int(distance_map(grid, goal)[tuple(spec["start"])])
        cells = [tuple(cell) for cell in path]
        first = cells.index(goal)
        last = len(cells) - 1
        while last > 0 and cells[last - 1] == goal:
            last -= 1
        waits = sum(a == b for a, b in zip(cells[:first], cells[1 : first + 1]))
        parts["aside"] += last - first
        parts["waits"] += waits
        parts["moves"] += first - waits - shortest
        if stage1:
            parts["stage 1"] += stage1.get(robot, shortest) - shortest
    return {"excess": result["sum_of_costs"] - result["lower_bound"], **parts}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    args = parser.parse_args()
    columns = ["excess", "stage 1", "aside", "waits", "moves"]
    print(f"| runs | run | SoC | lower bound | SoC / lower bound | {' | '.join(columns)} |")
    print("|---|---|---|---|---|" + "---|" * len(columns))
    for directory in args.runs:
        totals = dict.fromkeys(columns, 0)
        soc = bound = 0
        for path in sorted(directory.rglob("result.json")):
            result = json.loads(path.read_text())
            if not result.get("success"):
                blanks = " | ".join("" for _ in columns)
                print(f"| {directory.name} | {path.parent.name[:40]} | not solved | | | {blanks} |")
                continue
            parts = split_excess(result, stage1_lengths(path.parent))
            soc, bound = soc + result["sum_of_costs"], bound + result["lower_bound"]
            for key in columns:
                totals[key] = None if totals[key] is None or parts[key] is None else totals[key] + parts[key]
            row = " | ".join("-" if parts[key] is None else str(parts[key]) for key in columns)
            ratio = result["sum_of_costs"] / result["lower_bound"]
            print(
                f"| {directory.name} | {path.parent.name[:40]} | {result['sum_of_costs']} | {result['lower_bound']} "
                f"| {ratio:.3f} | {row} |"
            )
        if bound:
            row = " | ".join("-" if totals[key] is None else str(totals[key]) for key in columns)
            print(f"| {directory.name} | all solved | {soc} | {bound} | {soc / bound:.3f} | {row} |")


if __name__ == "__main__":
    main()
