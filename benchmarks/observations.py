"""Which observation encoder learns single-robot paths best: the measurement behind the default.

    python benchmarks/observations.py [--seeds 5] [--agent tuned] [--scenarios paper3 warehouse]

For each encoder (``cell``, the tuned preset's, ``relative``, ``window``) the agent preset is
trained on every single robot of each scenario until its greedy rollout first reaches the goal
(checked every 100 steps); a run that never solves counts at its budget. ``onehot`` gives the
network the same input as ``cell`` (SB3 one-hot encodes cell indices) and so learns the same.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics

import torch as th
from omegaconf import OmegaConf
from per_overhead import solve_runs

from dcte_sb3.config import load_group_config
from dcte_sb3.rl.agent import model_factory
from dcte_sb3.world import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--agent", default="tuned")
    parser.add_argument("--scenarios", nargs="+", default=["paper3", "warehouse"])
    parser.add_argument("--encoders", nargs="+", default=["cell", "relative", "window"])
    args = parser.parse_args()
    th.set_num_threads(1)
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, 1 torch thread, "
        f"Python {platform.python_version()}; agent {args.agent}"
    )
    print("| scenario | observation | solved | optimal paths | median steps to solve |\n|---|---|---|---|---|")
    for scenario_name in args.scenarios:
        scenario = load_scenario(scenario_name)
        for encoder in args.encoders:
            agent = load_group_config("agent", args.agent)
            OmegaConf.update(agent, "env.observation", encoder)
            steps, solved, optimal = solve_runs(scenario, agent, model_factory(agent), args.seeds)
            runs = len(steps)
            median = statistics.median(steps)
            print(f"| {scenario_name} | {encoder} | {solved}/{runs} | {optimal}/{runs} | {median:,.0f} |")


if __name__ == "__main__":
    main()
