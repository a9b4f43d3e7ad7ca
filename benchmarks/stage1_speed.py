"""Stage 1's speed with ``MlpPolicy`` against ``EmbeddingMlpPolicy`` on the same robots, paired.

    python benchmarks/stage1_speed.py [--scen movingai/room-64-64-8-even-1.scen] [--robots 1 2 3 4] [--repeats 2]

Each robot trains as stage 1 trains it (the tuned preset, its budget and early stopping, one torch
thread), once per policy per repeat, alternating which goes first. Both policies compute the same
network from the same seed, so the env steps must agree; the table gives the wall time and the
ratio per robot (medians over repeats).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch as th

from dcte_sb3.config import load_group_config
from dcte_sb3.envs import SingleRobotGridEnv
from dcte_sb3.pipeline.individual import robot_seed, single_robot_budget
from dcte_sb3.rl.agent import env_options, model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.world import load_scenario
from dcte_sb3.world.grid import distance_map

POLICIES = ("MlpPolicy", "EmbeddingMlpPolicy")


def train(agent, scenario, robot: int) -> tuple[int, float]:
    start, goal = scenario.starts[robot], scenario.goals[robot]
    shortest = int(distance_map(scenario.grid, goal)[start])
    early = agent.early_stopping
    began = time.perf_counter()
    result = train_on_grid(
        lambda: SingleRobotGridEnv(scenario.grid, start, goal, **env_options(agent)),
        model_factory(agent),
        total_timesteps=single_robot_budget(agent, shortest),
        n_envs=int(agent.n_envs),
        seed=robot_seed(0, robot),
        check_freq=int(early.check_freq),
        patience=early.patience,
        lowest_cost=shortest,
    )
    return result.env_steps, time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scen", default="movingai/room-64-64-8-even-1.scen")
    parser.add_argument("--robots", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    th.set_num_threads(1)
    scenario = load_scenario(args.scen, num_robots=max(args.robots))
    agents = {}
    for policy in POLICIES:
        agents[policy] = load_group_config("agent", "tuned")
        agents[policy].model.policy = policy
    print(f"{args.scen}, tuned preset, {args.repeats} repeats\n")
    print("| robot | env steps | MlpPolicy s | EmbeddingMlpPolicy s | speed-up |")
    print("|---|---|---|---|---|")
    ratios = []
    for robot in args.robots:
        times: dict[str, list[float]] = {policy: [] for policy in POLICIES}
        steps = set()
        for repeat in range(args.repeats):
            order = POLICIES if repeat % 2 == 0 else POLICIES[::-1]
            for policy in order:
                env_steps, seconds = train(agents[policy], scenario, robot - 1)
                steps.add(env_steps)
                times[policy].append(seconds)
        mlp, embedding = (statistics.median(times[policy]) for policy in POLICIES)
        ratios.append(mlp / embedding)
        shown = ", ".join(f"{s:,}" for s in sorted(steps))
        print(f"| {robot} | {shown} | {mlp:.1f} | {embedding:.1f} | {mlp / embedding:.2f}x |", flush=True)
    print(f"\nmedian speed-up {statistics.median(ratios):.2f}x")


if __name__ == "__main__":
    main()
