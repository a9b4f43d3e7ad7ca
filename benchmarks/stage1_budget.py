"""What stage 1 needs per robot: env steps to a first solved greedy path against path length.

    python benchmarks/stage1_budget.py [--scenarios movingai/room-32-32-4-even-1.scen ...] [--robots 8]
                                       [--budget 100000] [overrides ...]   # e.g. model.gradient_steps=2

Trains the agent preset (``agent=tuned`` unless overridden) on each of the first ``--robots``
robots of each scenario alone, with a fixed large budget so that the budget does not decide the
outcome, and the preset's early stopping. Prints per robot its shortest-path length, the steps to
its first solved greedy path and to the end of training, the path it kept and the seconds it
took, then the ratio of first-success steps to ``500 x length + 2,000``: the rule the tuned
preset's budget (``single_robot_timesteps + single_robot_timesteps_per_step x length``) is
set against.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import torch as th
from hydra import compose, initialize_config_dir

from dcte_sb3.config import CONF_DIR
from dcte_sb3.rl.agent import model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.stages.individual import single_robot_envs
from dcte_sb3.world import distance_map, load_scenario

DEFAULT_SCENARIOS = ["movingai/room-32-32-4-even-1.scen", "movingai/room-64-64-8-even-1.scen"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=DEFAULT_SCENARIOS)
    parser.add_argument("--robots", type=int, default=8)
    parser.add_argument("--budget", type=int, default=100_000)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides of the agent, e.g. agent=paper")
    args = parser.parse_intermixed_args()
    th.set_num_threads(1)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        agent = compose("config", overrides=args.overrides).agent
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"overrides: {args.overrides}, budget {args.budget:,} per robot\n")
    print("| scenario | robot | shortest | first solved at | trained steps | path kept | s | first / (500 d + 2000) |")
    print("|---|---|---|---|---|---|---|---|")
    ratios = []
    for name in args.scenarios:
        scenario = load_scenario(name, num_robots=args.robots)
        for robot, spec in enumerate(scenario.robots):
            shortest = int(distance_map(scenario.grid, spec.goal)[spec.start])
            if shortest == 0:
                continue
            started = time.perf_counter()
            make_env, make_eval_env = single_robot_envs(agent, scenario.grid, spec.start, spec.goal)
            result = train_on_grid(
                make_env,
                model_factory(agent),
                make_eval_env=make_eval_env,
                total_timesteps=args.budget,
                n_envs=int(agent.n_envs),
                seed=robot,
                check_freq=int(agent.early_stopping.check_freq),
                patience=agent.early_stopping.patience,
                lowest_cost=shortest,
            )
            first = result.first_success_step
            ratio = None if first is None else first / (500 * shortest + 2000)
            if ratio is not None:
                ratios.append(ratio)
            kept = "-" if result.best is None else result.best.steps
            print(
                f"| {scenario.name} | {robot + 1} | {shortest} | {first if first is not None else 'never'} "
                f"| {result.env_steps:,} | {kept} | {time.perf_counter() - started:.1f} "
                f"| {'-' if ratio is None else f'{ratio:.2f}'} |",
                flush=True,
            )
    if ratios:
        print(f"\nratio median {statistics.median(ratios):.2f}, max {max(ratios):.2f} over {len(ratios)} robots")


if __name__ == "__main__":
    main()
