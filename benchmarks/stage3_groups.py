"""Stage-3 groups of finished runs: how each ended (inference, a robot released, fine-tuning,
training, or not at all), the seconds each way took, and the robots released.

    python benchmarks/stage3_groups.py RUNS_DIR [RUNS_DIR ...] [--csv OUT.csv] [--commit SHA]

Reads every ``result.json`` under the given directories (single runs, sweeps, ladders). One row
per run: its scenario and pipeline, whether it solved and why not, its stage-3 groups by how they
ended (``solved_by``; a group that ended by inference with a robot released counts as
``released``, not ``by_inference``), the fine-tunings tried and solved, the seconds of each kind,
and of the robots released, how many rested on their goals when the window started and how many
were in a later round's group (replanned after their release); the last round with a group; and
the resolver's rollouts that failed, by why (``rollouts_collided``, ``rollouts_out_of_steps``,
``rollouts_refused_by_group_env``: the attempt records' ``resolver.failed``); the seconds of stage
1 (``stage1_s``, every decentralized planning of the run) and of stage 3 (``stage3_s``, its groups'
own wall times summed: work, which exceeds the elapsed time where groups run side by side), and
the run's sum of costs and lower bound. A group cut short by the run's time limit is not
recorded by the run and is not counted.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from rows import write_rows  # noqa: E402

KINDS = ("by_inference", "released", "fine_tuned", "trained", "failed")
ROLLOUT_FAILURES = ("collided", "out_of_steps", "refused_by_group_env")


def groups_of(result: dict) -> list[tuple[int, dict]]:
    """Each stage-3 group of a run, with the round it was in (1 for the first)."""
    found, round_number = [], 0
    for stage in result.get("stages") or []:
        if stage.get("name") == "conflict_detection":
            round_number = int(stage.get("round", round_number + 1))
        elif stage.get("name") == "joint_replanning":
            found.append((round_number, stage))
    return found


def kind_of(group: dict) -> str:
    how = group.get("solved_by")
    if how is None:
        return "failed"
    if how == "inference":
        return "released" if "released" in group else "by_inference"
    return how


def run_row(result: dict, commit: str) -> dict:
    """The row of one run (see the module docstring)."""
    groups = groups_of(result)
    counts, seconds, rollouts_failed = Counter(), Counter(), Counter()
    fine_tunings = fine_tunings_solved = 0
    released, resting, replanned_later = [], 0, 0
    for round_number, group in groups:
        kind = kind_of(group)
        counts[kind] += 1
        seconds[kind] += float(group.get("wall_time_s", 0.0))
        for attempt in group.get("attempts", []):
            resolver = attempt.get("resolver") or {}
            rollouts_failed.update(resolver.get("failed") or {})
            if "fine_tune_steps" in resolver:
                fine_tunings += 1
                fine_tunings_solved += str(resolver.get("result", "")).startswith("solved by fine-tuning")
            if "released" in resolver:
                resting += bool(resolver.get("released_resting"))
        if "released" in group:
            robot = int(group["released"])
            released.append(robot)
            replanned_later += any(later > round_number and robot in g["robots"] for later, g in groups)
    scenario = result.get("scenario") or {}
    row = {
        "commit": commit,
        "scenario": scenario.get("name", "") if isinstance(scenario, dict) else scenario,
        "pipeline": result.get("pipeline", ""),
        "success": bool(result.get("success")),
        "wall_time_s": result.get("wall_time_s"),
        "groups": len(groups),
        **{kind: counts[kind] for kind in KINDS},
        **{f"{kind}_s": round(seconds[kind], 1) for kind in KINDS},
        "fine_tunings": fine_tunings,
        "fine_tunings_solved": fine_tunings_solved,
        "released_resting": resting,
        "released_replanned_later": replanned_later,
        "rounds": max((round_number for round_number, _ in groups), default=0),
        "stage1_s": round(stage_seconds(result, "decentralized_planning"), 2),
        "stage3_s": round(stage_seconds(result, "joint_replanning"), 2),
        "sum_of_costs": result.get("sum_of_costs"),
        "lower_bound": result.get("lower_bound"),
        **{f"rollouts_{why}": rollouts_failed[why] for why in ROLLOUT_FAILURES},
        "failure": result.get("failure") or "",
    }
    return row


def stage_seconds(result: dict, name: str) -> float:
    """The wall time of every report of stage ``name`` in the run, summed."""
    return sum(float(stage.get("wall_time_s", 0.0)) for stage in result.get("stages", []) if stage.get("name") == name)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="directories searched for result.json")
    parser.add_argument("--csv", type=Path, help="write the rows here too")
    parser.add_argument("--commit", default="", help="the commit the runs were made at (a column)")
    args = parser.parse_args()
    files = sorted({path for root in args.runs for path in root.rglob("result.json")})
    if not files:
        parser.exit(2, f"stage3_groups: no result.json under {', '.join(map(str, args.runs))}\n")
    rows = [run_row(json.loads(path.read_text()), args.commit) for path in files]
    columns = ("scenario", "success", "rounds", "groups", *KINDS, "fine_tunings", "rollouts_refused_by_group_env")
    print(" | ".join(columns))
    for row in rows:
        print(" | ".join(str(row[column]) for column in columns))
    total = Counter()
    for row in rows:
        total.update({kind: row[kind] for kind in KINDS})
    kinds = ", ".join(f"{kind} {total[kind]}" for kind in KINDS)
    print(f"\n{len(rows)} runs, {sum(row['groups'] for row in rows)} groups: {kinds}")
    if args.csv:
        write_rows(args.csv, rows)


if __name__ == "__main__":
    main()
