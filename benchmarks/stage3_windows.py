"""Stage 3 on fixed collision windows: which joint-env settings learn a joint plan, over seeds.

    python benchmarks/stage3_windows.py [--seeds 5] [--first-seed 0] [--budget 15000]
                                        [--cases corridor open16 room32 room64 maze32 room32x32
                                                 maze32resting]
                                        [--agent tuned]
                                        [--variants "window (tuned)" ...] [--match TEXT]

The windows are the ones a run meets: the corridor pair of ``tests/test_stage3_windows.py`` (two
robots must pass each other by a siding while a third robot's confirmed path crosses the window),
and every group of the first stage-3 round on a 16 x 16 open grid and on MovingAI room-32-32-4
(``even-1``) with 16 robots, and the pairs of robots in step on one route of room-64-64-8
(``even-2`` and ``even-5``, 16 robots), from A* stage-1 paths so that the windows do not depend on
a learned stage. ``maze32``, ``room32x32`` and ``maze32resting`` hold windows of later rounds,
stored with the plan that posed them (``benchmarks/windows/``: hard ones of maze-32-32-2 runs with
32 robots and one solved at once, a pair of a room-32-32-4 run with 32 robots that no attempt
learned, and maze pairs of which one robot rests on its goal where the area's cheapest plan
keeps it; ``--match`` picks windows by name), each on the margin of its first area with a joint
plan. Each window is first solved by an exhaustive search over joint states, with the
reservations, which shows it has a joint plan and how short it can be. Then each variant of the agent preset
(``--agent``, default tuned) trains ``replan_jointly`` once per seed (one attempt, the given
budget for a pair in 5 x 5 cells, as stage 3 scales it with the area) and the table gives how many
seeds found a joint plan, their median steps to it and the seconds of all the variant's trainings
on the window (one torch thread; run nothing beside it when the seconds matter). The variant
``one robot alone`` trains the group's robot with the cheapest plan alone, the others held to
their paths, where the search finds one (``max_attempts=0, alone_attempts=1``; nothing trains
where none has).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import torch as th

from dcte_sb3.config import load_group_config
from dcte_sb3.plans.conflicts import cluster_conflicts, detect_conflicts, split_cluster
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.agent import joint_agent
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.search.joint_states import shortest_solution
from dcte_sb3.stages.individual import astar_individual_paths
from dcte_sb3.stages.replan import collision_area, conflict_partners, replan_jointly, window_env
from dcte_sb3.world import load_scenario, random_scenario

# Later rounds' windows, stored with the plan that posed them, by case.
STORED_WINDOWS = {
    case: tuple(Path(__file__).parent / "windows" / name for name in names)
    for case, names in {
        "maze32": (
            "maze32_even1_32robots.json",
            "maze32_even3_32robots.json",
            "maze32_even3_32robots_round10.json",
            "maze32_even1_32robots_seed2.json",
        ),
        "room32x32": ("room32_even3_32robots.json", "room32_even3_32robots_seed1.json"),
        # a robot of the group rests on its goal, and the area's cheapest plan keeps it there
        "maze32resting": ("maze32_even1_32robots_resting.json",),
    }.items()
}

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
    "gamma 0.99": {"joint_model": {"gamma": 0.99}},
    "gamma 0.7": {"joint_model": {"gamma": 0.7}},
    "3-step returns": {"joint_model": {"n_steps": 3}},
    "budget x2": {"budget_factor": 2},
    "exploration 0.15": {"joint_model": {"exploration_fraction": 0.15}},
    "exploration 0.2": {"joint_model": {"exploration_fraction": 0.2}},
    # the same exploration steps as the preset's budget: 0.3 of 30,000
    "budget x2, exploration 0.15": {"budget_factor": 2, "joint_model": {"exploration_fraction": 0.15}},
    # the preset's transitions per update in fewer, larger batches: less of torch's per-call cost
    "4 gradient steps of 64": {"joint_model": {"gradient_steps": 4, "batch_size": 64}},
    "2 gradient steps of 128": {"joint_model": {"gradient_steps": 2, "batch_size": 128}},
    # more updates per transition, or larger ones: the common windows' steps to a plan
    "16 gradient steps": {"joint_model": {"gradient_steps": 16}},
    "learning rate 0.002": {"joint_model": {"learning_rate": 0.002}},
    # exploration from a lower start (the agent: 1.0, annealed to 0.05 over 0.3 of the budget);
    # measured at 9daf745, before stage 3's initial_exploration_per_step, which now starts each
    # attempt at the lower of the two
    "initial exploration 0.5": {"joint_model": {"exploration_initial_eps": 0.5}},
    "initial exploration 0.3": {"joint_model": {"exploration_initial_eps": 0.3}},
    # the agent's progress shaping (+1 a step closer to the robot's goal, -1 a step away) is
    # undiscounted, so a plan in which one robot waits for the other is worth less; these give it
    # the learner's discount (potential-based: the best plan stays the best) or drop it
    "no shaping": {"joint_env": {"reward_shaping": False}},
    "shaping at gamma 0.9": {"joint_env": {"shaping_gamma": 0.9}},
    # stage 3's split of a group: the robot whose plan alone is cheapest, the others held to
    # their paths (the preset's retries after a failed joint training, here from the first)
    "one robot alone": {"replan": {"max_attempts": 0, "alone_attempts": 1}},
    # the paper's -1 for stepping back onto the start, which in a window is where the robot
    # stood at the window's first step: giving way often means stepping back onto it
    "no return penalty": {"joint_env": {"return_to_start_reward": 0.0}},
    "16 gradient steps, no return penalty": {
        "joint_model": {"gradient_steps": 16},
        "joint_env": {"return_to_start_reward": 0.0},
    },
    # a reserved robot running into a robot of the window ends the episode (a collision no
    # undone move resolves), instead of the episode going on from a state no plan may pass
    "hit ends the episode": {"joint_env": {"terminate_on_hit": True}},
    # stage 3's retries (the agent's joint_retry_model) with the hit ending the episode
    "16 gradient steps, hit ends the episode": {
        "joint_model": {"gradient_steps": 16},
        "joint_env": {"terminate_on_hit": True},
    },
    "one robot alone, no return penalty": {
        "replan": {"max_attempts": 0, "alone_attempts": 1},
        "joint_env": {"return_to_start_reward": 0.0},
    },
    # stage 3 gives the attempts that hold resting robots to their goals no return penalty
    # (pipeline.replan.rested_return_reward: 0); this is the paper's -1 there as everywhere
    "return penalty with resting robots": {"replan": {"rested_return_reward": None}},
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


def stored_windows(path: Path) -> list[tuple[str, PlanningProblem, Plan, tuple[int, ...], int]]:
    """The windows of ``path``: name, problem, the plan of their round, group and margin."""
    stored = json.loads(path.read_text())
    problem = PlanningProblem.from_scenario(load_scenario(stored["scenario"], num_robots=stored["num_robots"]))
    cases = []
    for window in stored["windows"]:
        plan = Plan(tuple(tuple(tuple(cell) for cell in path) for path in window["paths"]))
        group = tuple(robot - 1 for robot in window["robots"])
        cases.append((window["name"], problem, plan, group, int(window["margin"])))
    return cases


# The window settings of the default stage 3, for the search and the trainings alike.
STAGE3 = load_group_config("pipeline/replan", "joint_dqn")
WINDOW = {"margin": STAGE3.margin, "max_conflict_steps": STAGE3.max_conflict_steps}


def window_joint_env(problem, plan, group, margin: int, options: dict):
    """The joint env of the group's window at ``margin``, as stage 3's first attempt builds it."""
    conflicts = detect_conflicts(plan)
    area = collision_area(problem, plan, group, conflicts, **(WINDOW | {"margin": margin}))
    # the group's conflict partners outside it are not reserved, as in stage 3
    return window_env(problem, plan, area, options, unconfirmed=conflict_partners(group, conflicts))


def shortest_joint_plan(problem, plan, group, margin: int = WINDOW["margin"]) -> int | None:
    """Fewest steps to a joint plan in the window's joint env of the tuned preset."""
    _, options = joint_agent(load_group_config("agent", "tuned"))
    solution = shortest_solution(window_joint_env(problem, plan, group, margin, options))
    return None if solution is None else len(solution)


CASES = ("corridor", "open16", "room32", "room64", *STORED_WINDOWS)


def window_cases(names, match: str | None = None) -> list[tuple[str, PlanningProblem, Plan, tuple[int, ...], int]]:
    """The windows of the named cases (``CASES``), whose name holds ``match`` if given: name,
    problem, the plan of their round, group and margin."""
    cases = []
    for name in names:
        if name == "corridor":
            cases.append(("corridor", *corridor_case(), WINDOW["margin"]))
        elif name == "open16":
            groups = first_round_groups(random_scenario(size=16, density=0.0, num_robots=16, instance=0))
            cases += [(f"open16 robots {g[0] + 1}-{g[1] + 1}", p, pl, g, WINDOW["margin"]) for p, pl, g in groups]
        elif name == "room32":
            groups = first_round_groups(load_scenario("movingai/room-32-32-4-even-1.scen", num_robots=16))
            cases += [(f"room32 robots {g[0] + 1}-{g[1] + 1}", p, pl, g, WINDOW["margin"]) for p, pl, g in groups]
        elif name == "room64":
            # the groups of robots in step on one route, the longest windows of the first round
            for scen in ("even-2", "even-5"):
                groups = first_round_groups(load_scenario(f"movingai/room-64-64-8-{scen}.scen", num_robots=16))
                cases += [
                    (f"room64 {scen} robots {g[0] + 1}-{g[1] + 1}", p, pl, g, WINDOW["margin"])
                    for p, pl, g in groups
                    if sum(set(c.robots) == set(g) for c in detect_conflicts(pl)) > 4
                ]
        elif name in STORED_WINDOWS:
            for path in STORED_WINDOWS[name]:
                cases += stored_windows(path)
        else:
            raise ValueError(f"unknown case {name!r}")
    return [case for case in cases if match is None or match in case[0]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first-seed to first-seed + seeds - 1")
    parser.add_argument("--budget", type=int, default=15000, help="joint_timesteps: a pair's budget in 5 x 5 cells")
    parser.add_argument("--cases", nargs="+", default=list(CASES))
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS))
    parser.add_argument("--agent", default="tuned", help="the agent preset the variants change")
    parser.add_argument("--match", help="only the windows whose name holds this text")
    args = parser.parse_args()
    th.set_num_threads(1)
    try:
        cases = window_cases(args.cases, args.match)
    except ValueError as error:
        parser.error(str(error))
    print(f"| window | shortest joint plan | {' | '.join(args.variants)} |")
    print("|---|---|" + "---|" * len(args.variants))
    for name, problem, plan, group, margin in cases:
        conflicts = detect_conflicts(plan)
        window = WINDOW | {"margin": margin}
        cells = []
        for variant in args.variants:
            agent = load_group_config("agent", args.agent)
            changes = dict(VARIANTS[variant])
            agent.joint_timesteps = args.budget * changes.pop("budget_factor", 1)
            stage = changes.pop("replan", {})
            for section, values in changes.items():
                for key, value in values.items():
                    agent[section][key] = value
            solved = []
            began = time.perf_counter()
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                context = RunContext(agent=agent, seed=seed)
                # the whole budget, without stage 3's give-up: the variants' learning is compared
                settings = (
                    {"max_attempts": 1, "alone_attempts": 0, "max_areas": 1, "give_up_steps": None} | window | stage
                )
                replan = replan_jointly(problem, plan, group, conflicts, context, **settings)
                if replan.segments is not None:
                    solved.append(replan.report.env_steps)
            steps = f", median {statistics.median(solved):,.0f} steps" if solved else ""
            cells.append(f"{len(solved)}/{args.seeds}{steps}, {time.perf_counter() - began:.1f} s")
        shortest = shortest_joint_plan(problem, plan, group, margin)
        print(f"| {name} | {shortest if shortest is not None else 'none'} | {' | '.join(cells)} |", flush=True)


if __name__ == "__main__":
    started = time.perf_counter()
    main()
    print(f"\n{time.perf_counter() - started:,.0f} s")
