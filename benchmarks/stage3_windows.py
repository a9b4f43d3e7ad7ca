"""Stage 3 on fixed collision windows: which joint-env settings learn a joint plan, over seeds.

    python benchmarks/stage3_windows.py [--seeds 5] [--budget 15000] [--cases corridor open16 room32 room64]
                                        [--agent tuned] [--variants "window (tuned)" ...]

The windows are the ones a run meets: the corridor pair of ``tests/test_stage3_windows.py``
(two robots must pass each other by a siding while a third robot's confirmed path crosses the
window), and every group of the first stage-3 round on a 16 x 16 open grid and on MovingAI
room-32-32-4 (``even-1``) with 16 robots, and the pairs of robots in step on one route of
room-64-64-8 (``even-2`` and ``even-5``, 16 robots), from A* stage-1 paths so that the windows do not
depend on a learned stage. Each window is first solved by an exhaustive search over joint
states, with the reservations, which shows it has a joint plan and how short it can be. Then
each variant of the agent preset (``--agent``, default tuned) trains ``replan_jointly`` once per seed (one attempt, the
given budget for a pair in 5 x 5 cells) and the table gives how many seeds found a joint plan
and their median steps to it.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch as th

from dcte_sb3.config import load_group_config
from dcte_sb3.envs.search import shortest_solution
from dcte_sb3.pipeline.conflicts import cluster_conflicts, detect_conflicts, split_cluster
from dcte_sb3.pipeline.individual import astar_individual_paths
from dcte_sb3.pipeline.plan import Plan
from dcte_sb3.pipeline.problem import PlanningProblem, RunContext
from dcte_sb3.pipeline.replan import collision_area, replan_jointly, window_env
from dcte_sb3.rl.agent import joint_agent
from dcte_sb3.world import load_scenario, random_scenario

VARIANTS = {
    # the preset before the dense-cluster work: one-hot cells, parked robots frozen, 4 gradient steps
    "onehot, parked": {
        "joint_env": {"observation": "onehot", "park_at_goal": True},
        "joint_model": {"gradient_steps": 4},
    },
    "window, parked": {"joint_env": {"observation": "window", "park_at_goal": True}},
    "window (tuned)": {},
    # per-robot utilities plus pairwise terms, summed into the joint values (dcte_sb3.rl.factored)
    "factored": {"joint_model": {"policy": "FactoredMlpPolicy"}},
}


def corridor_case() -> tuple[PlanningProblem, Plan, tuple[int, ...]]:
    """Two robots swap ends of a corridor with one siding; a third crosses it at t = 2."""
    rows = ["@@@.@.@", ".......", "@@@@@.@"]
    grid = np.array([[cell == "@" for cell in row] for row in rows])
    east = tuple((1, col) for col in range(7))
    west = tuple((1, col) for col in range(6, -1, -1))
    crossing = ((0, 5), (0, 5), (1, 5), (2, 5))
    plan = Plan((east, west, crossing))
    return PlanningProblem(grid, (east[0], west[0], crossing[0]), (east[-1], west[-1], crossing[-1])), plan, (0, 1)


def first_round_groups(scenario) -> list[tuple[PlanningProblem, Plan, tuple[int, ...]]]:
    problem = PlanningProblem.from_scenario(scenario)
    individual = astar_individual_paths(problem, range(problem.n_robots), None)
    plan = Plan(tuple(individual.paths[robot] for robot in range(problem.n_robots)))
    conflicts = detect_conflicts(plan)
    groups = [g for cluster in cluster_conflicts(conflicts) for g in split_cluster(cluster, conflicts, 2)]
    return [(problem, plan, group) for group in groups]


# The window settings of the default stage 3, for the search and the trainings alike.
STAGE3 = load_group_config("pipeline/replan", "joint_dqn")
WINDOW = {"margin": STAGE3.margin, "max_conflict_steps": STAGE3.max_conflict_steps}


def shortest_joint_plan(problem, plan, group) -> int | None:
    """Fewest steps to a joint plan in the window's joint env of the tuned preset."""
    area = collision_area(problem, plan, group, detect_conflicts(plan), **WINDOW)
    _, options = joint_agent(load_group_config("agent", "tuned"))
    solution = shortest_solution(window_env(problem, plan, area, options))
    return None if solution is None else len(solution)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--budget", type=int, default=15000, help="joint_timesteps: a pair's budget in 5 x 5 cells")
    parser.add_argument("--cases", nargs="+", default=["corridor", "open16", "room32", "room64"])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS))
    parser.add_argument("--agent", default="tuned", help="the agent preset the variants change")
    args = parser.parse_args()
    th.set_num_threads(1)
    cases = []
    for name in args.cases:
        if name == "corridor":
            cases.append(("corridor", *corridor_case()))
        elif name == "open16":
            groups = first_round_groups(random_scenario(size=16, density=0.0, num_robots=16, instance=0))
            cases += [(f"open16 robots {g[0] + 1}-{g[1] + 1}", p, pl, g) for p, pl, g in groups]
        elif name == "room32":
            groups = first_round_groups(load_scenario("movingai/room-32-32-4-even-1.scen", num_robots=16))
            cases += [(f"room32 robots {g[0] + 1}-{g[1] + 1}", p, pl, g) for p, pl, g in groups]
        elif name == "room64":
            # the groups of robots in step on one route, the longest windows of the first round
            for scen in ("even-2", "even-5"):
                groups = first_round_groups(load_scenario(f"movingai/room-64-64-8-{scen}.scen", num_robots=16))
                cases += [
                    (f"room64 {scen} robots {g[0] + 1}-{g[1] + 1}", p, pl, g)
                    for p, pl, g in groups
                    if sum(set(c.robots) == set(g) for c in detect_conflicts(pl)) > 4
                ]
    print(f"| window | shortest joint plan | {' | '.join(args.variants)} |")
    print("|---|---|" + "---|" * len(args.variants))
    for name, problem, plan, group in cases:
        cells = []
        for variant in args.variants:
            agent = load_group_config("agent", args.agent)
            for section, values in VARIANTS[variant].items():
                for key, value in values.items():
                    agent[section][key] = value
            agent.joint_timesteps = args.budget
            solved = []
            for seed in range(args.seeds):
                context = RunContext(agent=agent, seed=seed)
                replan = replan_jointly(problem, plan, group, detect_conflicts(plan), context, max_attempts=1, **WINDOW)
                if replan.segments is not None:
                    solved.append(replan.report.env_steps)
            steps = f", median {statistics.median(solved):,.0f} steps" if solved else ""
            cells.append(f"{len(solved)}/{args.seeds}{steps}")
        shortest = shortest_joint_plan(problem, plan, group)
        print(f"| {name} | {shortest if shortest is not None else 'none'} | {' | '.join(cells)} |", flush=True)


if __name__ == "__main__":
    started = time.perf_counter()
    main()
    print(f"\n{time.perf_counter() - started:,.0f} s")
