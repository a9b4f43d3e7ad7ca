"""The pretrained joint resolver's greedy inference on stage-3 windows it never trained on (issue 42).

    python benchmarks/resolver_windows.py [--train-windows 8000] [--gradient-steps 4000]
        [--dagger-rounds 2] [--eval-windows 300] [--channels 16 32 32] [--csv rows.csv]

Windows come from generated maps (:mod:`dcte_sb3.pretrain.windows`: rooms, mazes, random
obstacles, 8 to 32 robots on shortest paths of their own, one pair's conflict): the training
windows from seed 0, the evaluation windows from seed 1, so no evaluation window is a training
one (the maps are drawn anew). The resolver is a PERDQN on the ``canvas`` observation with a
:class:`~dcte_sb3.rl.canvas.CanvasCNN` extractor, pretrained on the exact search's plans (DQfD's
margin and TD losses, :mod:`dcte_sb3.pretrain.resolver`), then ``--dagger-rounds`` rounds that
add the search's plans from the states its greedy rollouts reach. After each round the table
gives, on the training windows and the fresh ones: the share solved by one greedy rollout, the
median ratio of a solved rollout's cost to the window's lowest sum of costs (the search's,
offline), the share of solved rollouts within 1.05 of it, and milliseconds per window (the
rollout and the env). Targets (issue 42): 90 % solved, within 1.05, at most 20 ms per window.
The issue's other windows (``benchmarks/windows/``) are not in this table yet.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import torch as th
from rows import write_rows

from dcte_sb3.pretrain.resolver import (
    PretrainSettings,
    dagger_demonstrations,
    greedy_rollout,
    pretrain_steps,
    teacher_demonstrations,
)
from dcte_sb3.pretrain.windows import Window, windows
from dcte_sb3.rl.canvas import CanvasCNN
from dcte_sb3.rl.per_dqn import PERDQN
from dcte_sb3.search.joint_states import lowest_sum_of_costs


def evaluate(model: PERDQN, sample: list[Window], kind: str, round_: int) -> list[dict]:
    rows = []
    for index, window in enumerate(sample):
        env = window.env()
        started = time.perf_counter()
        rollout = greedy_rollout(model, env)
        seconds = time.perf_counter() - started
        lowest = lowest_sum_of_costs(window.env())
        rows.append(
            dict(
                round=round_,
                windows=kind,
                index=index,
                family=window.family,
                solved=rollout.solved,
                cost=rollout.cost,
                lowest_cost=lowest,
                teacher_steps=len(window.teacher),
                ms=round(1000 * seconds, 2),
            )
        )
    return rows


def summary(rows: list[dict]) -> str:
    solved = [row for row in rows if row["solved"]]
    ratios = [row["cost"] / max(1, row["lowest_cost"]) for row in solved]
    within = sum(ratio <= 1.05 for ratio in ratios) / len(ratios) if ratios else 0.0
    median = statistics.median(ratios) if ratios else float("nan")
    ms = statistics.median(row["ms"] for row in rows)
    return f"{len(solved) / len(rows):.1%} solved | cost / lowest {median:.3f} | {within:.0%} within 1.05 | {ms:.1f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train-windows", type=int, default=8000)
    parser.add_argument("--gradient-steps", type=int, default=4000)
    parser.add_argument("--dagger-rounds", type=int, default=2)
    parser.add_argument("--eval-windows", type=int, default=300)
    parser.add_argument("--channels", type=int, nargs="+", default=[16, 32, 32])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--csv", type=Path)
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    th.manual_seed(0)
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, torch {th.__version__}"
    )
    started = time.perf_counter()
    source = windows(seed=0)
    train = [next(source) for _ in range(args.train_windows)]
    fresh_source = windows(seed=1)
    fresh = [next(fresh_source) for _ in range(args.eval_windows)]
    print(f"{len(train)} training windows in {time.perf_counter() - started:.0f} s")
    extractor = {"size": 11, "channels": tuple(args.channels)}
    model = PERDQN(
        "MlpPolicy",
        train[0].env(),
        learning_rate=1e-3,
        gamma=0.9,
        buffer_size=1000,
        seed=0,
        policy_kwargs={
            "net_arch": [256],
            "features_extractor_class": CanvasCNN,
            "features_extractor_kwargs": extractor,
        },
    )
    rng = np.random.default_rng(0)
    demonstrations = teacher_demonstrations(train)
    settings = PretrainSettings(gradient_steps=args.gradient_steps)
    rows = []
    for round_ in range(args.dagger_rounds + 1):
        if round_:
            more = dagger_demonstrations(model, train)
            demonstrations.extend(more)
        began = time.perf_counter()
        pretrain_steps(model, demonstrations, settings, rng)
        print(f"round {round_}: {len(demonstrations)} transitions, {time.perf_counter() - began:.0f} s of training")
        for kind, sample in (("training", train[: args.eval_windows]), ("fresh", fresh)):
            rows += (found := evaluate(model, sample, kind, round_))
            print(f"  {kind} windows: {summary(found)}", flush=True)
    if args.csv:
        write_rows(args.csv, rows)
        print(f"rows: {args.csv}")


if __name__ == "__main__":
    main()
