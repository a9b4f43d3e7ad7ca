"""The pretrained joint resolver's greedy inference on windows it never trained on (issue 42).

    python benchmarks/resolver_windows.py [--resolver PATH] [--windows 1000] [--window-seed 1001]
        [--stored] [--csv rows.csv]

Two sets, neither trained nor tuned on:

* ``fresh``: ``--windows`` pair windows of generated maps (:mod:`dcte_sb3.pretrain.windows`:
  rooms, mazes, random obstacles), drawn from window seed ``--window-seed``. ``dcte-pretrain``
  trains on window seed ``2 * seed`` and measures its rounds on ``2 * seed + 1`` (0 and 1 for the
  shipped resolver): keep this seed apart from both.
* ``stored`` (with ``--stored``): the windows of real runs in ``benchmarks/windows/`` (MovingAI
  maze-32-32-2 and room-32-32-4 at 32 robots), as stage 3's first attempt makes them; a window
  over the resolver's canvas, or of a group of three, is counted as unsolved (``fits`` false).

Two rollouts per window in the window's env on the resolver's canvas, nothing searched: its
plain greedy actions (``greedy``), and its greedy actions among those that collide with nothing
in the next step (``masked``, as stage 3 rolls it out); solved if every robot reaches its goal
without a collision; its sum of costs over the window's
lowest (:func:`~dcte_sb3.search.joint_states.lowest_sum_of_costs`, measured offline after the
rollout), also as stage 3 keeps a masked one, without the waits and loops it does not need;
milliseconds per window (the rollout and the env's steps). Targets (issue 42): 90 %
solved, at most 1.05 times the lowest cost, at most 20 ms per window.
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import statistics
import time
from pathlib import Path

import torch as th
from rows import write_rows
from stage3_windows import STORED_WINDOWS, WINDOW, stored_windows

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.pretrain.windows import windows
from dcte_sb3.rl.resolver import RESOLVER_ENV, ROBOTS, load_resolver, resolver_rollout
from dcte_sb3.search.joint_states import lowest_sum_of_costs
from dcte_sb3.stages.replan import collision_area, conflict_partners, window_env
from dcte_sb3.stages.replan.plan_check import without_needless_waits

#: the two ways of rolling the resolver out: its plain greedy actions, and those among the joint
#: actions that collide with nothing in the next step (what stage 3 does)
ROLLOUTS = {"greedy": False, "masked": True}


def measured(model, env, **row) -> dict:
    for name, masked in ROLLOUTS.items():
        started = time.perf_counter()
        rollout = resolver_rollout(model, env, masked=masked)
        ms = 1000 * (time.perf_counter() - started)
        solved = rollout.solved
        row |= {f"{name}_solved": solved, f"{name}_cost": rollout.cost if solved else None, f"{name}_ms": round(ms, 2)}
        if masked:  # what stage 3 keeps of it: without the waits and loops it does not need
            row["masked_kept_cost"] = without_needless_waits(env, rollout).cost if solved else None
    return row | dict(lowest_cost=lowest_sum_of_costs(env))


def fresh_rows(model, canvas: int, count: int, seed: int) -> list[dict]:
    rows = []
    for index, window in enumerate(itertools.islice(windows(seed=seed, canvas=canvas), count)):
        env = window.env(observation_kwargs={"size": canvas})
        rows.append(measured(model, env, windows="fresh", case=str(index), family=window.family, fits=True))
    return rows


def stored_rows(model, canvas: int) -> list[dict]:
    rows = []
    options = RESOLVER_ENV | {"observation_kwargs": {"size": canvas}}
    for path in itertools.chain.from_iterable(STORED_WINDOWS.values()):
        for name, problem, plan, group, margin in stored_windows(path):
            conflicts = detect_conflicts(plan)
            area = collision_area(problem, plan, group, conflicts, **(WINDOW | {"margin": margin}))
            case = dict(windows="stored", case=f"{path.stem}: {name}", family=path.stem.split("_")[0])
            unfit = {f"{name}_{key}": value for name in ROLLOUTS for key, value in UNSOLVED.items()}
            unfit |= dict(fits=False, lowest_cost=None, masked_kept_cost=None)
            if len(group) != ROBOTS:  # the resolver plans for pairs; stage 3 trains the rest
                rows.append(case | unfit)
                continue
            try:
                env = window_env(problem, plan, area, options, unconfirmed=conflict_partners(group, conflicts))
            except ValueError:  # over the canvas
                rows.append(case | unfit)
                continue
            rows.append(measured(model, env, **case, fits=True))
    return rows


UNSOLVED = {"solved": False, "cost": None, "ms": None}


def summary(rows: list[dict], rollout: str) -> str:
    solved = [row for row in rows if row[f"{rollout}_solved"]]
    ratios = [row[f"{rollout}_cost"] / max(1, row["lowest_cost"]) for row in solved]
    within = sum(ratio <= 1.05 for ratio in ratios) / len(ratios) if ratios else 0.0
    median = statistics.median(ratios) if ratios else float("nan")
    ms = statistics.median(row[f"{rollout}_ms"] for row in rows if row[f"{rollout}_ms"] is not None)
    return (
        f"{rollout}: {len(solved)} of {len(rows)} solved ({len(solved) / len(rows):.1%}) | cost / lowest, median"
        f" {median:.3f} | {within:.0%} of the solved within 1.05 | {ms:.1f} ms per window (median)"
    )


def report(title: str, rows: list[dict]) -> None:
    print(title)
    for rollout in ROLLOUTS:
        print(f"  {summary(rows, rollout)}")
    kept = [row["masked_kept_cost"] / max(1, row["lowest_cost"]) for row in rows if row["masked_solved"]]
    if kept:
        within = sum(ratio <= 1.05 for ratio in kept) / len(kept)
        median = statistics.median(kept)
        print(f"  masked, as stage 3 keeps it: cost / lowest, median {median:.3f} | {within:.0%} within 1.05")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolver", type=Path, help="an artefact of dcte-pretrain (default: the shipped one)")
    parser.add_argument("--windows", type=int, default=1000)
    parser.add_argument("--window-seed", type=int, default=1001)
    parser.add_argument("--stored", action="store_true", help="also the windows of benchmarks/windows/")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--csv", type=Path)
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    resolver = load_resolver(args.resolver)
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"torch {th.__version__}, {args.threads} thread(s); resolver {resolver.card['digest']} "
        f"({resolver.card.get('command', '?')})"
    )
    rows = fresh_rows(resolver.model, resolver.canvas, args.windows, args.window_seed)
    report(f"fresh windows (window seed {args.window_seed}):", rows)
    for family in ("random", "room", "maze"):
        report(f"  of them on {family} maps:", [row for row in rows if row["family"] == family])
    if args.stored:
        stored = stored_rows(resolver.model, resolver.canvas)
        report("stored windows (benchmarks/windows/):", stored)
        rows += stored
    if args.csv:
        write_rows(args.csv, [row | {"resolver": resolver.card["digest"]} for row in rows])
        print(f"rows: {args.csv}")


if __name__ == "__main__":
    main()
