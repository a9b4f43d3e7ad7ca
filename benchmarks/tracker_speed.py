"""How much faster than real time the pybullet LIMO tracker runs, and how well it tracks.

    python benchmarks/tracker_speed.py [--repeats 5] [--scenarios paper3 room warehouse]

Each scenario's optimal plan (CBS) is tracked ``--repeats`` times in DIRECT mode at 1/240 s
physics steps with the default tracker settings; the target is at least 20x real time on paper3
with three robots. Rows also give the solver-iteration variants, since the constraint solver is
most of the cost.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics

from dcte_sb3.baselines.cbs import conflict_based_search
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.tracker import PybulletTracker, track_plan
from dcte_sb3.world import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--scenarios", nargs="+", default=["paper3", "room", "warehouse"])
    parser.add_argument("--solver-iterations", type=int, nargs="+", default=[10, 5])
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(
        "| scenario | robots | solver iterations | success | sim s | median wall s | median x real time "
        "| max CTE m | max RMS CTE m | min robot distance m | contacts |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in args.scenarios:
        scenario = load_scenario(name)
        plan = conflict_based_search(scenario.grid, scenario.starts, scenario.goals, 60).plan
        problem = PlanningProblem.from_scenario(scenario)
        for iterations in args.solver_iterations:
            records = [
                track_plan(problem, plan, tracker=PybulletTracker(solver_iterations=iterations))[1]
                for _ in range(args.repeats)
            ]
            wall = statistics.median(r.wall_time_s for r in records)
            sim = records[0].sim_time_s
            cte = max(robot.max_cross_track_error_m for r in records for robot in r.robots)
            rms = max(robot.rms_cross_track_error_m for r in records for robot in r.robots)
            distance = min(r.min_robot_distance_m for r in records if r.min_robot_distance_m is not None)
            contacts = sum(r.robot_robot_contacts + r.robot_obstacle_contacts for r in records)
            print(
                f"| {name} | {scenario.n_robots} | {iterations} | {sum(r.success for r in records)}/{len(records)} "
                f"| {sim:.1f} | {wall:.2f} | {sim / wall:.1f} | {cte:.3f} | {rms:.3f} | {distance:.2f} | {contacts} |"
            )


if __name__ == "__main__":
    main()
