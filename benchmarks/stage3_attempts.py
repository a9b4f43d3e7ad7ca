"""Stage-3 attempts of finished runs, by window length: which windows the joint learner solves.

    python benchmarks/stage3_attempts.py RUNS_DIR [RUNS_DIR ...] [--bucket 5]

Reads every ``result.json`` under the given directories (single runs, sweeps, ladders) and every
joint-replanning attempt recorded in its stage reports (``attempts``: the area's rows, columns and
steps ``t``, and how it ended). The table gives, per group size and window length in steps
(``t_end - t_start``, in buckets), the attempts, how many learned a joint plan, the median env
steps of those that did, and the median and largest env steps to their first solved greedy
rollout (recorded in runs from this revision on; "-" for older runs). Attempts cut short by a
run's time limit are not recorded by the run and are not counted.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
from pathlib import Path


def attempts_of(result: dict) -> list[tuple[int, int, bool, int | None, int | None]]:
    """``(robots, window steps, solved, env steps, env steps to the first solved rollout)`` per
    joint-replanning attempt of one run."""
    found = []
    for stage in result.get("stages") or []:
        if stage.get("name") != "joint_replanning":
            continue
        for attempt in stage.get("attempts", []):
            if "t" not in attempt:
                continue
            solved = str(attempt.get("result", "")).startswith("solved")
            steps = attempt["t"][1] - attempt["t"][0]
            first = attempt.get("first_success_step")
            found.append((len(stage.get("robots", [])), steps, solved, attempt.get("env_steps"), first))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="directories searched for result.json")
    parser.add_argument("--bucket", type=int, default=5, help="window steps per row")
    args = parser.parse_args()
    rows: dict[tuple[int, int], list[tuple[bool, int | None, int | None]]] = collections.defaultdict(list)
    files = sorted({path for root in args.runs for path in root.rglob("result.json")})
    for path in files:
        for robots, steps, solved, env_steps, first in attempts_of(json.loads(path.read_text())):
            rows[(robots, steps // args.bucket * args.bucket)].append((solved, env_steps, first))
    print(f"{len(files)} runs, {sum(len(v) for v in rows.values())} stage-3 attempts\n")
    print(
        "| robots | window steps | attempts | solved | median env steps of the solved "
        "| env steps to the first solved rollout: median, largest |"
    )
    print("|---|---|---|---|---|---|")
    for (robots, low), outcomes in sorted(rows.items()):
        solved = [steps for ok, steps, _ in outcomes if ok and steps is not None]
        median = f"{statistics.median(solved):,.0f}" if solved else "-"
        firsts = [first for ok, _, first in outcomes if ok and first is not None]
        first = f"{statistics.median(firsts):,.0f}, {max(firsts):,}" if firsts else "-"
        share = sum(ok for ok, _, _ in outcomes)
        print(f"| {robots} | {low}-{low + args.bucket - 1} | {len(outcomes)} | {share} | {median} | {first} |")


if __name__ == "__main__":
    main()
