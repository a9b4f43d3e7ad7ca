"""Raw env steps per second (random actions, no learning) for 1, 3 and 5 robots.

    python benchmarks/env_throughput.py [--steps 20000]

Compare with SB3's own DQN loop, which runs about 800 steps/s with one env on this machine:
the env should cost a small fraction of that.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from dcte_sb3.envs import scenario_env
from dcte_sb3.world import load_scenario


def measure(env, steps: int, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, env.action_space.n, size=steps)
    env.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    args = parser.parse_args()
    warehouse = load_scenario("warehouse")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print("| env | robots | observation | steps/s |")
    print("|---|---|---|---|")
    for observation in ("onehot", "cell", "relative", "window"):
        env = scenario_env(warehouse, "single", 0, observation=observation, terminate_on_collision=False)
        print(f"| SingleRobotGridEnv | 1 | {observation} | {measure(env, args.steps):,.0f} |")
        for n in (1, 3, 5):
            env = scenario_env(
                warehouse, "joint", list(range(n)), observation=observation, terminate_on_collision=False
            )
            print(f"| JointActionGridEnv | {n} | {observation} | {measure(env, args.steps):,.0f} |")


if __name__ == "__main__":
    main()
