"""Which observation encoder learns single-robot paths best: the measurement behind the default.

    python benchmarks/observations.py [--seeds 5] [--agent tuned] [--scenarios paper3 warehouse]

For each encoder (``onehot``, ``relative``, ``window``) the agent preset is trained on every single
robot of each scenario until its greedy rollout first reaches the goal (checked every 100 steps);
a run that never solves counts at its budget.
"""

from __future__ import annotations

import argparse
import platform
import statistics

import torch as th
from omegaconf import OmegaConf

from dcte_sb3.config import load_group_config
from dcte_sb3.rl.agent import env_options, model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.world import distance_map, load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--agent", default="tuned")
    parser.add_argument("--scenarios", nargs="+", default=["paper3", "warehouse"])
    parser.add_argument("--encoders", nargs="+", default=["onehot", "relative", "window"])
    args = parser.parse_args()
    th.set_num_threads(1)
    print(f"machine: {platform.machine()}, 1 torch thread, Python {platform.python_version()}; agent {args.agent}")
    print("| scenario | observation | solved | optimal paths | median steps to solve |\n|---|---|---|---|---|")
    for scenario_name in args.scenarios:
        scenario = load_scenario(scenario_name)
        for encoder in args.encoders:
            agent = load_group_config("agent", args.agent)
            OmegaConf.update(agent, "env.observation", encoder)
            budget = agent.single_robot_timesteps
            steps, solved, optimal = [], 0, 0
            for robot, spec in enumerate(scenario.robots):
                shortest = distance_map(scenario.grid, spec.goal)[spec.start]
                for seed in range(args.seeds):
                    result = train_on_grid(
                        lambda robot=robot, scenario=scenario, agent=agent: scenario.single_robot_env(
                            robot, **env_options(agent)
                        ),
                        model_factory(agent),
                        total_timesteps=budget,
                        n_envs=agent.n_envs,
                        seed=seed,
                        check_freq=100,
                        patience=0,
                    )
                    found = result.best is not None
                    solved += found
                    optimal += found and result.best.steps == shortest
                    steps.append(result.first_success_step if found else budget)
            runs = len(steps)
            median = statistics.median(steps)
            print(f"| {scenario_name} | {encoder} | {solved}/{runs} | {optimal}/{runs} | {median:,.0f} |")


if __name__ == "__main__":
    main()
