"""Stage-3 attempts of finished runs: which windows the joint learner solves, and how well.

    python benchmarks/stage3_attempts.py RUNS_DIR [RUNS_DIR ...] [--bucket 5]

Reads every ``result.json`` under the given directories (single runs, sweeps, ladders) and every
joint-replanning attempt recorded in its stage reports (``attempts``: the area's rows, columns and
steps ``t``, and how it ended). The first table gives, per group size and window length in steps
(``t_end - t_start``, in buckets), the attempts, how many the area search skipped untrained
because their area holds no joint plan, how many learned a joint plan, the median env steps of
those that did, and the median and largest env steps to their first solved greedy rollout ("-"
where runs predate the record). The second, for attempts the area search decided (runs from
0d4b2b8 on), goes by the length of the area's shortest joint plan (``fewest_steps``) instead,
which is what the learner has to find, and adds the learned plans' sum of costs over the area's
lowest (``cost / lowest_cost``). Attempts cut short by a run's time limit are not recorded by the
run and are not counted.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
from pathlib import Path


def attempts_of(result: dict) -> list[dict]:
    """Each joint-replanning attempt of one run, with ``robots`` (the group's size), ``steps``
    (the window's), ``solved`` and ``skipped`` added."""
    found = []
    for stage in result.get("stages") or []:
        if stage.get("name") != "joint_replanning":
            continue
        for attempt in stage.get("attempts", []):
            if "t" not in attempt:
                continue
            outcome = str(attempt.get("result", ""))
            found.append(
                attempt
                | {
                    "robots": len(stage.get("robots", [])),
                    "steps": attempt["t"][1] - attempt["t"][0],
                    "solved": outcome.startswith("solved"),
                    "skipped": "not trained" in outcome,
                }
            )
    return found


def median_text(values: list[float], spec: str = ",.0f") -> str:
    return format(statistics.median(values), spec) if values else "-"


def first_success_text(attempts: list[dict]) -> str:
    firsts = [a["first_success_step"] for a in attempts if a["solved"] and a.get("first_success_step") is not None]
    return f"{median_text(firsts)}, {max(firsts):,}" if firsts else "-"


def by_window(attempts: list[dict], bucket: int) -> None:
    rows: dict[tuple[int, int], list[dict]] = collections.defaultdict(list)
    for attempt in attempts:
        rows[(attempt["robots"], attempt["steps"] // bucket * bucket)].append(attempt)
    print(
        "| robots | window steps | attempts | skipped: no joint plan | solved | median env steps of the solved "
        "| env steps to the first solved rollout: median, largest |"
    )
    print("|---|---|---|---|---|---|---|")
    for (robots, low), group in sorted(rows.items()):
        solved = [a["env_steps"] for a in group if a["solved"] and a.get("env_steps") is not None]
        skipped = sum(a["skipped"] for a in group)
        print(
            f"| {robots} | {low}-{low + bucket - 1} | {len(group)} | {skipped} | {sum(a['solved'] for a in group)} "
            f"| {median_text(solved)} | {first_success_text(group)} |"
        )


def by_shortest_plan(attempts: list[dict], bucket: int) -> None:
    searched = [a for a in attempts if a.get("fewest_steps") is not None and not a["skipped"]]
    if not searched:
        print("no attempt with an area search (runs before 0d4b2b8)")
        return
    rows: dict[tuple[int, int], list[dict]] = collections.defaultdict(list)
    for attempt in searched:
        rows[(attempt["robots"], attempt["fewest_steps"] // bucket * bucket)].append(attempt)
    print(
        "| robots | shortest joint plan, steps | attempts trained | solved | median env steps of the solved "
        "| env steps to the first solved rollout: median, largest | cost / lowest cost: median, largest "
        "| at the lowest cost |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for (robots, low), group in sorted(rows.items()):
        solved = [a for a in group if a["solved"]]
        ratios = [a["cost"] / a["lowest_cost"] for a in solved if a.get("cost") is not None and a.get("lowest_cost")]
        ratio = f"{median_text(ratios, '.3f')}, {max(ratios):.3f}" if ratios else "-"
        lowest = sum(a.get("lowest_cost") is not None and a.get("cost") == a["lowest_cost"] for a in solved)
        print(
            f"| {robots} | {low}-{low + bucket - 1} | {len(group)} | {len(solved)} "
            f"| {median_text([a['env_steps'] for a in solved])} | {first_success_text(group)} | {ratio} | {lowest} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="directories searched for result.json")
    parser.add_argument("--bucket", type=int, default=5, help="steps per row")
    args = parser.parse_args()
    files = sorted({path for root in args.runs for path in root.rglob("result.json")})
    attempts = [attempt for path in files for attempt in attempts_of(json.loads(path.read_text()))]
    print(f"{len(files)} runs, {len(attempts)} stage-3 attempts\n")
    by_window(attempts, args.bucket)
    print()
    by_shortest_plan(attempts, args.bucket)


if __name__ == "__main__":
    main()
