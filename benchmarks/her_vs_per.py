"""Hindsight relabelling (SB3's HerReplayBuffer) against prioritized replay on the goal-conditioned
stage-1 task: one policy for every start and goal of a map.

    python benchmarks/her_vs_per.py [--map movingai/room-32-32-4-even-1.scen] [--timesteps 150000]
        [--checkpoints 50000 100000 150000] [--seeds 0 1] [--tasks 100] [--n-jobs 2]

Variants, all DQN with the shared-policy preset's network and replay settings
(conf/pipeline/plan_individually/shared_policy.yaml over the tuned agent):

- ``per_local_shaped``: PERDQN on ``GoalConditionedGridEnv`` (cell, goal offset, walls) with
  progress shaping: what ``pipeline/plan_individually=shared_policy`` trains;
- ``per_goal_sparse``: PERDQN on ``HindsightGoalGridEnv`` (walls, achieved and desired goal) with
  the paper's sparse rewards;
- ``her_goal_sparse``: DQN with ``HerReplayBuffer`` (``future``, 4 sampled goals) on the same env
  and rewards. PER and HER do not combine here: HER rewrites a transition's goal and reward at
  sampling time, so one stored priority cannot stand for the TD errors of its relabelled copies.

At each checkpoint the greedy policy runs on the same ``--tasks`` random start and goal pairs of the
map (drawn once, seed 12345); the table gives the tasks reached per variant and seed, and the
wall time of the training.
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import torch as th
from hydra.utils import instantiate
from omegaconf import OmegaConf
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

from dcte_sb3.config import load_group_config
from dcte_sb3.envs import GoalConditionedGridEnv, HindsightGoalGridEnv
from dcte_sb3.rl.callbacks import greedy_rollout
from dcte_sb3.world import load_scenario

VARIANTS = ("per_local_shaped", "per_goal_sparse", "her_goal_sparse")


def model_settings() -> dict:
    agent = load_group_config("agent", "tuned")
    shared = load_group_config("pipeline/plan_individually", "shared_policy")
    return OmegaConf.to_container(OmegaConf.merge(agent.model, shared.model), resolve=True)


def make_env(variant: str, grid: np.ndarray):
    if variant == "per_local_shaped":
        return GoalConditionedGridEnv(grid, reward_shaping=True)
    return HindsightGoalGridEnv(grid)


def tasks(grid: np.ndarray, count: int) -> list[dict]:
    env = GoalConditionedGridEnv(grid)
    rng = np.random.default_rng(12345)
    picks = [rng.choice(len(env.task_cells), size=2, replace=False) for _ in range(count)]
    return [{"start": tuple(env.task_cells[a]), "goal": tuple(env.task_cells[b])} for a, b in picks]


class Checkpoints(BaseCallback):
    """Greedy success on the fixed tasks at each checkpoint (env steps)."""

    def __init__(self, env, task_list: list[dict], checkpoints: list[int]) -> None:
        super().__init__()
        self.env, self.tasks, self.pending = env, task_list, sorted(checkpoints)
        self.reached: dict[int, int] = {}
        self.seconds: dict[int, float] = {}
        self.started = time.perf_counter()
        self.evaluating = 0.0

    def _on_step(self) -> bool:
        while self.pending and self.num_timesteps >= self.pending[0]:
            began = time.perf_counter()
            checkpoint = self.pending.pop(0)
            self.reached[checkpoint] = sum(
                greedy_rollout(self.model, self.env, options=task).solved for task in self.tasks
            )
            self.evaluating += time.perf_counter() - began
            self.seconds[checkpoint] = time.perf_counter() - self.started - self.evaluating
        return True


def run(job: tuple[str, int, str, list[int], int]) -> tuple[str, int, dict[int, int], dict[int, float]]:
    variant, seed, scen, checkpoints, n_tasks = job
    th.set_num_threads(1)
    grid = load_scenario(scen, num_robots=1).grid
    settings = model_settings()
    if variant == "her_goal_sparse":
        settings["replay_buffer_class"] = HerReplayBuffer
        settings["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    vec_env = make_vec_env(lambda: make_env(variant, grid), n_envs=8, seed=seed)
    model = instantiate(settings, _convert_="all")(env=vec_env, seed=seed)
    callback = Checkpoints(make_env(variant, grid), tasks(grid, n_tasks), checkpoints)
    model.learn(max(checkpoints), callback=callback)
    return variant, seed, callback.reached, callback.seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--map", default="movingai/room-32-32-4-even-1.scen")
    parser.add_argument("--timesteps", type=int, default=150_000)
    parser.add_argument("--checkpoints", type=int, nargs="+", default=None)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--tasks", type=int, default=100)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    args = parser.parse_args()
    checkpoints = args.checkpoints or [args.timesteps // 3, 2 * args.timesteps // 3, args.timesteps]
    jobs = [(variant, seed, args.map, checkpoints, args.tasks) for variant in args.variants for seed in args.seeds]
    with ProcessPoolExecutor(args.n_jobs) as pool:
        results = list(pool.map(run, jobs))
    print(f"{args.map}, {args.tasks} fixed tasks, seeds {args.seeds}, {args.n_jobs} jobs at a time\n")
    header = " | ".join(f"reached at {c:,}" for c in checkpoints)
    print(f"| variant | {header} | training s at {checkpoints[-1]:,} (median) |")
    print("|---|" + "---|" * len(checkpoints) + "---|")
    for variant in args.variants:
        rows = [r for r in results if r[0] == variant]
        cells = []
        for checkpoint in checkpoints:
            reached = [r[2][checkpoint] for r in rows]
            cells.append(f"{' / '.join(map(str, reached))} (median {statistics.median(reached):g})")
        seconds = statistics.median(r[3][checkpoints[-1]] for r in rows)
        print(f"| {variant} | " + " | ".join(cells) + f" | {seconds:.0f} |")


if __name__ == "__main__":
    main()
