"""How often the paper's agent learns each robot's path alone, in stage 1's own trainings.

    python benchmarks/paper_stage1.py [--seeds 20] [--scenario paper3] [--out FILE.csv] [overrides ...]
    python benchmarks/paper_stage1.py +agent.env.max_episode_steps=200      # a variant

Trains every robot of the scenario alone exactly as a ``dcte-run`` of that seed trains it in
stage 1 (``agent=paper`` unless the overrides give another agent; the run's robot seeds, budget
and stop rules), and counts, per robot, the seeds whose training kept a path. Beside it, what the
training episodes saw: how many reached the goal, and the step of the first greedy rollout that
did. A robot without a path ends the run in stage 1 ("stage 1 found no path for robot(s) ..."),
so the success of a run's stage 1 is the product over its robots. ``--out`` writes one row per
robot and seed.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import statistics
import time

import torch as th
from hydra import compose, initialize_config_dir
from rows import write_rows
from stable_baselines3.common.callbacks import BaseCallback

from dcte_sb3.config import CONF_DIR
from dcte_sb3.rl.agent import model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.stages.individual import robot_seed, single_robot_budget, single_robot_envs
from dcte_sb3.world import distance_map, load_scenario


class EpisodeOutcomes(BaseCallback):
    """Counts the training episodes that ended on the goal, and all that ended."""

    def __init__(self) -> None:
        super().__init__()
        self.episodes = 0
        self.reached = 0

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done:
                self.episodes += 1
                self.reached += bool(info.get("is_success"))
        return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--scenario", default="paper3")
    parser.add_argument("--out", help="CSV of one row per robot and seed")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, as for dcte-run (default agent=paper)")
    args = parser.parse_intermixed_args()
    th.set_num_threads(1)
    overrides = list(args.overrides)
    if not any(override.startswith("agent=") for override in overrides):
        overrides.insert(0, "agent=paper")
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        agent = compose("config", overrides=overrides).agent
    scenario = load_scenario(args.scenario)
    python = platform.python_version()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {python}, torch {th.__version__}")
    print(f"{scenario.name}, overrides {overrides}, seeds 0 to {args.seeds - 1}\n")
    rows = []
    for seed in range(args.seeds):
        for robot, spec in enumerate(scenario.robots):
            shortest = int(distance_map(scenario.grid, spec.goal)[spec.start])
            make_env, make_eval_env = single_robot_envs(agent, scenario.grid, spec.start, spec.goal)
            outcomes = EpisodeOutcomes()
            started = time.perf_counter()
            result = train_on_grid(
                make_env,
                model_factory(agent),
                make_eval_env=make_eval_env,
                total_timesteps=single_robot_budget(agent, shortest),
                n_envs=int(agent.n_envs),
                seed=robot_seed(seed, robot),
                check_freq=int(agent.early_stopping.check_freq),
                patience=agent.early_stopping.patience,
                lowest_cost=shortest,
                callback=outcomes,
            )
            row = {
                "seed": seed,
                "robot": robot + 1,
                "shortest": shortest,
                "learned": result.best is not None,
                "path_steps": None if result.best is None else result.best.steps,
                "first_solved_at": result.first_success_step,
                "episodes": outcomes.episodes,
                "episodes_at_goal": outcomes.reached,
                "env_steps": result.env_steps,
                "seconds": round(time.perf_counter() - started, 2),
            }
            rows.append(row)
            print(", ".join(f"{key} {value}" for key, value in row.items()), flush=True)
    print()
    print("| robot | shortest | learned | path steps median | first solved at median | episodes at goal median |")
    print("|---|---|---|---|---|---|")
    for robot in range(1, scenario.n_robots + 1):
        mine = [row for row in rows if row["robot"] == robot]
        learned = [row for row in mine if row["learned"]]
        steps = statistics.median(row["path_steps"] for row in learned) if learned else "-"
        first = statistics.median(row["first_solved_at"] for row in learned) if learned else "-"
        reached = statistics.median(row["episodes_at_goal"] for row in mine)
        print(f"| {robot} | {mine[0]['shortest']} | {len(learned)}/{len(mine)} | {steps} | {first} | {reached} |")
    seeds_all = sum(all(row["learned"] for row in rows if row["seed"] == seed) for seed in range(args.seeds))
    print(f"\nseeds whose stage 1 learned every robot's path: {seeds_all}/{args.seeds}")
    if args.out:
        write_rows(pathlib.Path(args.out), rows)


if __name__ == "__main__":
    main()
