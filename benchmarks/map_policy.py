"""A map's shared stage-1 policy on random start and goal pairs: how many its greedy rollouts
reach, at what cost against the shortest path, and what training it took (issue 43's measure).

    python benchmarks/map_policy.py [--pairs 1000] [--pair-seed 1] [--csv OUT.csv] [overrides ...]
    # e.g. scenario=movingai scenario.path=movingai/room-32-32-4-even-1.scen \
    #      pipeline.plan_individually.timesteps=100000

The overrides are dcte-run's; ``pipeline/plan_individually=shared_policy`` is added. The policy is
trained as stage 1 trains it (``learn_shared_policy_paths``), or loaded from its cache entry
(``pipeline.plan_individually.cache_dir``; the row says which). The pairs are distinct cells of the
map's largest free area drawn with ``--pair-seed``, apart from the policy's own seed. Each
rollout's cost is its steps; a pair is ``reached`` if the rollout ends on the goal without a
collision. One row per pair in ``--csv``; the summary prints the share reached, the cost over
the shortest distance (median, 95th percentile, share within 1.02) of those reached, and the
milliseconds per rollout. Targets (issue 43): 99 % reached, at most 1.02 times the shortest path.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch as th
from hydra import compose, initialize_config_dir
from hydra.utils import get_class, instantiate

from dcte_sb3.cli.run import EXIT_SUCCESS  # noqa: F401  (registers the config resolvers)
from dcte_sb3.config import CONF_DIR
from dcte_sb3.envs.goal_conditioned import GoalConditionedGridEnv
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.callbacks import greedy_rollout
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.shared_policy import _policy_settings
from dcte_sb3.world.grid import distance_map
from dcte_sb3.world.random_grid import largest_free_area

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ladder import machine  # noqa: E402
from rows import write_rows  # noqa: E402


def random_pairs(grid: np.ndarray, count: int, seed: int) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """``count`` (start, goal) pairs of distinct cells of ``grid``'s largest free area."""
    cells = np.argwhere(largest_free_area(grid))
    rng = np.random.default_rng(seed)
    pairs = []
    for _ in range(count):
        start, goal = rng.choice(len(cells), 2, replace=False)
        pairs.append((tuple(map(int, cells[start])), tuple(map(int, cells[goal]))))
    return pairs


def pair_rows(policy, grid: np.ndarray, options: dict, pairs) -> list[dict]:
    """One row per pair: the greedy rollout's outcome, steps and milliseconds, the shortest distance."""
    env = GoalConditionedGridEnv(grid, **options)
    rows = []
    for start, goal in pairs:
        shortest = int(distance_map(grid, goal)[start])
        started = time.perf_counter()
        rollout = greedy_rollout(policy, env, options={"start": start, "goal": goal})
        ms = 1000 * (time.perf_counter() - started)
        rows.append(
            {
                "start": f"{start[0]} {start[1]}",
                "goal": f"{goal[0]} {goal[1]}",
                "shortest": shortest,
                "reached": bool(rollout.solved),
                "steps": rollout.steps,
                "ratio": round(rollout.steps / shortest, 4) if rollout.solved else "",
                "rollout_ms": round(ms, 2),
            }
        )
    return rows


def summary(rows: list[dict], trained: dict) -> str:
    reached = [row for row in rows if row["reached"]]
    ratios = sorted(float(row["ratio"]) for row in reached)
    p95 = ratios[int(0.95 * (len(ratios) - 1))] if ratios else float("nan")
    within = sum(ratio <= 1.02 for ratio in ratios)
    return (
        f"reached {len(reached)} of {len(rows)} ({100 * len(reached) / len(rows):.1f} %); cost over the shortest"
        f" path of those: median {statistics.median(ratios) if ratios else float('nan'):.3f}, 95th percentile"
        f" {p95:.3f}, within 1.02: {within} ({100 * within / len(rows):.1f} % of all pairs); rollout median"
        f" {statistics.median(row['rollout_ms'] for row in rows):.2f} ms; policy {trained}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=1000)
    parser.add_argument("--pair-seed", type=int, default=1)
    parser.add_argument("--csv", type=Path, help="write one row per pair here")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, as for dcte-run")
    args = parser.parse_args()
    th.set_num_threads(1)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("config", overrides=["pipeline/plan_individually=shared_policy", *args.overrides])
    scenario = instantiate(cfg.scenario, _convert_="all")
    stage = instantiate(cfg.pipeline.plan_individually, _convert_="all")
    context = RunContext(agent=cfg.agent, seed=0)
    problem = PlanningProblem.from_scenario(scenario)
    started = time.perf_counter()
    report = stage(problem, (), context).report  # trains the policy, or finds it in the cache
    shared = report.details["shared_policy"]
    trained = {"trained": shared["trained"], "env_steps": shared["env_steps"], "wall_time_s": shared["wall_time_s"]}
    agent, options = _policy_settings(context, stage.keywords.get("model"), stage.keywords.get("env"))
    policy = get_class(agent.model._target_).load(shared["path"], device="cpu")
    rows = pair_rows(policy, scenario.grid, options, random_pairs(scenario.grid, args.pairs, args.pair_seed))
    total = time.perf_counter() - started
    print(f"{scenario.name}: {summary(rows, trained)}; {total:.1f} s in all")
    print(f"machine: {machine()}; overrides: {args.overrides}")
    if args.csv:
        write_rows(args.csv, [{"scenario": scenario.name, **trained, **row} for row in rows])


if __name__ == "__main__":
    main()
