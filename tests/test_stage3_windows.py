"""Stage 3 on a fixed dense window: a pair that must pass each other in a corridor, with another
robot's reservations in the window (benchmarks/stage3_windows.py runs it over seeds and variants)."""

import json
from pathlib import Path

import numpy as np
import pytest

from dcte_sb3.config import load_group_config
from dcte_sb3.envs.codec import decode_joint_action
from dcte_sb3.envs.search import shortest_solution
from dcte_sb3.pipeline.conflicts import detect_conflicts
from dcte_sb3.pipeline.plan import Plan
from dcte_sb3.pipeline.problem import PlanningProblem, RunContext
from dcte_sb3.pipeline.replan import collision_area, replan_jointly, window_env
from dcte_sb3.pipeline.splice import splice_paths
from dcte_sb3.rl.agent import joint_agent
from dcte_sb3.world.grid import STOP

# A one-cell corridor with a siding above (1, 3). Robot 1 sits on its goal (1, 3), right under
# the siding; robot 2 runs the corridor west to east through it; robot 3's confirmed path drops
# through (1, 5) at t = 2 and 3. Robot 1 must step into the siding and back while robot 2
# passes and keeps clear of robot 3.
ROWS = ["@@@.@.@", ".......", "@@@@@.@"]
UP, DOWN = 0, 1
GRID = np.array([[cell == "@" for cell in row] for row in ROWS])
PARKED = ((1, 3),)
EAST = tuple((1, col) for col in range(7))
CROSSING = ((0, 5), (0, 5), (1, 5), (2, 5))


def corridor():
    plan = Plan((PARKED, EAST, CROSSING))
    problem = PlanningProblem(GRID, (PARKED[0], EAST[0], CROSSING[0]), (PARKED[-1], EAST[-1], CROSSING[-1]))
    return problem, plan


def agent(**joint_env):
    preset = load_group_config("agent", "tuned")
    preset.joint_timesteps = 15000
    for key, value in joint_env.items():
        preset.joint_env[key] = value
    return preset


def test_the_case_is_a_dense_window_with_reservations():
    problem, plan = corridor()
    conflicts = detect_conflicts(plan)
    assert [(c.kind, c.robots, c.t) for c in conflicts] == [("vertex", (0, 1), 3)]
    area = collision_area(problem, plan, (0, 1), conflicts, margin=2)
    assert area.contains((1, 5)) and area.t_start <= 2 <= area.t_end  # robot 3 crosses inside it


@pytest.mark.slow
def test_the_tuned_joint_learner_moves_the_parked_robot_aside_within_a_small_budget():
    problem, plan = corridor()
    replan = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), RunContext(agent=agent(), seed=0))
    assert replan.segments is not None, replan.report.details["attempts"]
    assert replan.report.env_steps <= 2 * 15000
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments)
    assert detect_conflicts(spliced) == []  # robot 3 included
    assert (0, 3) in spliced.paths[0] and spliced.paths[0][-1] == (1, 3)  # aside into the siding, and back


def window_of(problem, plan, **joint_env):
    area = collision_area(problem, plan, (0, 1), detect_conflicts(plan), margin=2)
    _, options = joint_agent(agent(**joint_env))
    return window_env(problem, plan, area, options)


def test_exhaustive_search_finds_the_joint_plan_and_none_for_a_robot_parked_for_good():
    """The preset before froze parked robots: then no joint plan exists here at all."""
    problem, plan = corridor()
    solution = shortest_solution(window_of(problem, plan))
    # four steps: robot 1 up into the siding as robot 2 comes, and down once it has passed
    assert solution is not None and len(solution) == 4
    assert [decode_joint_action(action, 2)[0] for action in solution] == [UP, STOP, DOWN, STOP]
    assert shortest_solution(window_of(problem, plan, park_at_goal=True)) is None


def test_a_group_is_not_held_to_the_paths_of_robots_it_conflicts_with():
    """The warehouse's stage-1 paths (seed 0): the cluster 1, 3, 5, 7, 8 is replanned a pair at a
    time, 7 and 8 first. Robot 1, heading for robot 8 along row 4, crosses robot 8's local goal
    just after the window ends. Held to robot 1's path as if it were confirmed, the window has no
    joint plan at all (and the learner failed three attempts on it); robot 1 is not confirmed, as
    it conflicts with robot 8, and without it the window has a 5-step joint plan."""
    from dcte_sb3.pipeline.replan import conflict_partners
    from dcte_sb3.world import load_scenario

    paths = json.loads((Path(__file__).parent / "data" / "warehouse_stage1_paths.json").read_text())
    plan = Plan.from_lists(paths)
    problem = PlanningProblem.from_scenario(load_scenario("warehouse"))
    conflicts = detect_conflicts(plan)
    group = (6, 7)
    assert conflict_partners(group, conflicts) == (0, 2, 4)
    area = collision_area(problem, plan, group, conflicts, margin=2)
    _, options = joint_agent(agent())
    assert shortest_solution(window_env(problem, plan, area, options)) is None
    solution = shortest_solution(window_env(problem, plan, area, options, unconfirmed=(0, 2, 4)))
    assert solution is not None and len(solution) == 5
