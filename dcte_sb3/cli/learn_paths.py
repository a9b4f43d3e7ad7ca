"""``dcte-learn-paths``: the decentralized stage of DCTE on its own.

Every robot of a scenario learns its own start-to-goal path with PERDQN, ignoring the others,
and the learned paths are compared with the shortest ones. Exit status 0 when every robot found
a path, 1 when one did not, 2 for bad input.

    dcte-learn-paths [SCENARIO] [--agent tuned|paper] [--seed N] [--num-robots K]
"""

from __future__ import annotations

import argparse
import sys

import torch as th

from dcte_sb3.config import load_group_config
from dcte_sb3.rl.agent import env_options, model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.world import ScenarioError, distance_map, load_scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dcte-learn-paths", description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="paper3", help="bundled name or YAML/.scen file")
    parser.add_argument("--agent", default="tuned", help="conf/agent preset (tuned, paper)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--num-robots", type=int, default=None, help="agents to take from a .scen file")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario, num_robots=args.num_robots)
        agent = load_group_config("agent", args.agent)
    except (ScenarioError, FileNotFoundError) as error:
        print(f"dcte-learn-paths: {error}", file=sys.stderr)
        return 2
    th.set_num_threads(1)
    options = env_options(agent)
    print(
        f"{scenario.name}: {scenario.n_robots} robots on a {scenario.grid.shape[0]}x{scenario.grid.shape[1]} grid, "
        f"agent {args.agent}, seed {args.seed}"
    )
    print(f"{'robot':>5} {'learned':>8} {'shortest':>8} {'env steps':>10} {'seconds':>8}")
    all_found = True
    for robot, spec in enumerate(scenario.robots):
        result = train_on_grid(
            lambda robot=robot: scenario.single_robot_env(robot, **options),
            model_factory(agent),
            total_timesteps=agent.single_robot_timesteps,
            n_envs=agent.n_envs,
            seed=args.seed,
            check_freq=agent.early_stopping.check_freq,
            patience=agent.early_stopping.patience,
        )
        shortest = int(distance_map(scenario.grid, spec.goal)[spec.start])
        learned = str(result.best.steps) if result.best else "none"
        all_found &= result.best is not None
        print(f"{robot + 1:>5} {learned:>8} {shortest:>8} {result.env_steps:>10} {result.wall_time_s:>8.1f}")
    return 0 if all_found else 1


if __name__ == "__main__":
    sys.exit(main())
