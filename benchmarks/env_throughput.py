"""Raw env steps per second (random actions, no learning) for 1, 3 and 5 robots.

    python benchmarks/env_throughput.py [--steps 20000] [--part envs|vec|all]

Compare with SB3's own DQN loop, which runs about 800 steps/s with one env on this machine:
the env should cost a small fraction of that. ``--part vec``: env steps per second of the
vector envs the trainings use, 8 copies of stage 1's env (one robot, ``cell``) and of stage 3's
(a pair with reservations, ``window`` with the time feature, as the tuned preset), stepped one
after the other (``GridDummyVecEnv``) and in one batch (``GridBatchVecEnv``), in turn.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from dcte_sb3.envs import GridBatchVecEnv, GridDummyVecEnv, SpaceTimeReservations, scenario_env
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


def measure_vec(vec_env, steps: int, seed: int = 0) -> float:
    """Env steps (over all copies) per second of random actions in ``vec_env``."""
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, vec_env.action_space.n, size=(steps // vec_env.num_envs, vec_env.num_envs))
    vec_env.seed(seed)
    vec_env.reset()
    start = time.perf_counter()
    for action in actions:
        vec_env.step(action)
    return actions.size / (time.perf_counter() - start)


def vector_envs(steps: int, n_envs: int = 8, rounds: int = 3) -> None:
    warehouse = load_scenario("warehouse")
    # a third robot waiting on its start: a confirmed path
    reservations = SpaceTimeReservations.from_paths([[warehouse.robots[2].start]], warehouse.grid.shape)
    makers = {
        "stage 1: one robot, cell, exploring starts": lambda: scenario_env(
            warehouse, "single", 0, observation="cell", reward_shaping=True, exploring_starts=0.9
        ),
        "stage 3: a pair, window, time feature, reservations": lambda: scenario_env(
            warehouse,
            "joint",
            [0, 1],
            observation="window",
            time_feature=True,
            reservations=reservations,
            reward_shaping=True,
            terminate_on_collision=False,
            park_at_goal=False,
        ),
    }
    print(f"| env ({n_envs} copies) | one after the other (GridDummyVecEnv) | one batch (GridBatchVecEnv) | ratio |")
    print("|---|---|---|---|")
    for name, make in makers.items():
        one_by_one, batched = [], []
        for _ in range(rounds):
            one_by_one.append(measure_vec(GridDummyVecEnv([make] * n_envs), steps))
            batched.append(measure_vec(GridBatchVecEnv([make] * n_envs), steps))
        a, b = statistics.median(one_by_one), statistics.median(batched)
        print(f"| {name} | {a:,.0f} | {b:,.0f} | {b / a:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--part", choices=["envs", "vec", "all"], default="all")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    if args.part in ("vec", "all"):
        vector_envs(args.steps)
    if args.part == "vec":
        return
    warehouse = load_scenario("warehouse")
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
