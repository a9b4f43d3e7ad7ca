"""Stage 1 under agent variants on the same robots, paired: wall time, env steps and path cost.

    python benchmarks/stage1_speed.py [--scen movingai/room-64-64-8-even-1.scen] [--robots 1 2 3 4]
        [--repeats 2] [--seeds 0] [--variants "model.policy=MlpPolicy" "model.policy=EmbeddingMlpPolicy"]

A variant is a space-separated list of ``key=value`` overrides of the tuned agent preset
(``conf/agent/tuned.yaml``), e.g. ``"model.exploration_fraction=0.1"``; the first variant is the
reference of the ratios. Each robot trains as stage 1 trains it (its budget, early stopping, one
torch thread), once per variant per seed and repeat, the order alternating between runs; seed
``s`` is the robot's stage-1 seed of a run with ``seed=s``. The table gives per robot and variant
the median wall time, the env steps (all runs) and the greedy path's cost against the robot's
shortest path ("-": no path), then each variant's median time ratio to the reference and its
env steps over all robots and runs. The default pair compares ``MlpPolicy`` with ``EmbeddingMlpPolicy``, which compute
the same network from the same seed, so their env steps must agree.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch as th
import yaml
from omegaconf import OmegaConf

from dcte_sb3.config import load_group_config
from dcte_sb3.rl.agent import model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.stages.individual import robot_seed, single_robot_budget, single_robot_envs
from dcte_sb3.world import load_scenario
from dcte_sb3.world.grid import distance_map

DEFAULT_VARIANTS = ("model.policy=MlpPolicy", "model.policy=EmbeddingMlpPolicy")


def variant_agent(overrides: str):
    agent = load_group_config("agent", "tuned")
    for override in overrides.split():
        key, value = override.split("=", 1)
        OmegaConf.update(agent, key, yaml.safe_load(value), merge=False)
    return agent


def train(agent, scenario, robot: int, seed: int) -> tuple[int, int | None, int, float]:
    start, goal = scenario.starts[robot], scenario.goals[robot]
    shortest = int(distance_map(scenario.grid, goal)[start])
    early = agent.early_stopping
    began = time.perf_counter()
    make_env, make_eval_env = single_robot_envs(agent, scenario.grid, start, goal)
    result = train_on_grid(
        make_env,
        model_factory(agent),
        make_eval_env=make_eval_env,
        total_timesteps=single_robot_budget(agent, shortest),
        n_envs=int(agent.n_envs),
        seed=robot_seed(seed, robot),
        check_freq=int(early.check_freq),
        patience=early.patience,
        lowest_cost=shortest,
    )
    cost = None if result.best is None else result.best.steps
    return result.env_steps, cost, shortest, time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scen", default="movingai/room-64-64-8-even-1.scen")
    parser.add_argument("--robots", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--variants", nargs="+", default=list(DEFAULT_VARIANTS))
    args = parser.parse_args()
    th.set_num_threads(1)
    scenario = load_scenario(args.scen, num_robots=max(args.robots))
    agents = {variant: variant_agent(variant) for variant in args.variants}
    print(
        f"{args.scen}, tuned preset, seeds {args.seeds}, {args.repeats} repeats; seconds are medians, steps all runs\n"
    )
    print("| robot | shortest | " + " | ".join(f"`{v}` s, steps, cost" for v in args.variants) + " |")
    print("|---|---|" + "---|" * len(args.variants))
    ratios: dict[str, list[float]] = {variant: [] for variant in args.variants}
    total_steps = dict.fromkeys(args.variants, 0)
    runs = [(seed, repeat) for seed in args.seeds for repeat in range(args.repeats)]
    for robot in args.robots:
        seconds: dict[str, list[float]] = {variant: [] for variant in args.variants}
        steps: dict[str, list[int]] = {variant: [] for variant in args.variants}
        costs: dict[str, set] = {variant: set() for variant in args.variants}
        for run, (seed, _) in enumerate(runs):
            for variant in args.variants if run % 2 == 0 else args.variants[::-1]:
                env_steps, cost, shortest, spent = train(agents[variant], scenario, robot - 1, seed)
                total_steps[variant] += env_steps
                seconds[variant].append(spent)
                steps[variant].append(env_steps)
                costs[variant].add("-" if cost is None else cost)
        cells = []
        for variant in args.variants:
            median = statistics.median(seconds[variant])
            ratios[variant].append(median / statistics.median(seconds[args.variants[0]]))
            shown_steps = ", ".join(f"{s:,}" for s in steps[variant])
            shown_costs = ", ".join(str(c) for c in sorted(costs[variant], key=str))
            cells.append(f"{median:.1f}; {shown_steps}; {shown_costs}")
        print(f"| {robot} | {shortest} | " + " | ".join(cells) + " |", flush=True)
    print()
    for variant in args.variants[1:]:
        print(f"`{variant}`: median time ratio to `{args.variants[0]}` {statistics.median(ratios[variant]):.2f}")
    for variant in args.variants:
        print(f"`{variant}`: {total_steps[variant]:,} env steps over all robots and runs")


if __name__ == "__main__":
    main()
