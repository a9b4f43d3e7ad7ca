"""A robot whose start is its goal (as MovingAI agents can be): done at t = 0, cost 0, keeps its cell."""

import numpy as np
import pytest

from dcte_sb3.baselines.cbs import CBSPipeline
from dcte_sb3.envs import JointActionGridEnv, SingleRobotGridEnv
from dcte_sb3.pipeline.dcte import DCTEPipeline
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.individual import astar_individual_paths, learn_individual_paths
from dcte_sb3.stages.replan import replan_prioritized
from dcte_sb3.world import load_scenario, make_scenario

# robot 2 stays on (1, 2), beside robot 1's straight way along row 0, and robot 3's way down
# column 2 runs through it: robot 3 goes round it, or robot 2 steps aside and back
GRID = np.zeros((3, 5), dtype=bool)
ROBOTS = [((0, 0), (0, 4)), ((1, 2), (1, 2)), ((0, 2), (2, 2))]


def test_the_loader_takes_movingai_agents_whose_start_is_their_goal():
    scenario = load_scenario("movingai/room-32-32-4-even-3.scen", num_robots=16)
    assert scenario.robots[14].start == scenario.robots[14].goal == (14, 14)
    assert scenario.map_name == "room-32-32-4"


def test_both_envs_count_such_a_robot_as_arrived_from_the_start():
    env = SingleRobotGridEnv(GRID, (1, 2), (1, 2))
    _, info = env.reset(seed=0)
    assert info["is_success"] and env.at_goal.all()
    _, reward, terminated, truncated, info = env.step(0)
    assert terminated and not truncated and reward == 0.0 and info["positions"].tolist() == [[1, 2]]

    joint = JointActionGridEnv(GRID, [(1, 2), (0, 0)], [(1, 2), (0, 1)])
    _, info = joint.reset(seed=0)
    assert not info["is_success"] and joint.at_goal.tolist() == [True, False]
    _, reward, terminated, _, info = joint.step(0 + 5 * 3)  # robot 1 up (stays: it is done), robot 2 right
    assert terminated and info["is_success"] and reward == pytest.approx(1.0)
    assert info["positions"].tolist() == [[1, 2], [0, 1]]


def test_dcte_keeps_the_robot_on_its_cell_at_cost_zero():
    scenario = make_scenario(GRID, ROBOTS)
    result = DCTEPipeline(astar_individual_paths, replan_prioritized).run(scenario, RunContext(agent=None))
    assert result.success, result.failure
    assert result.plan.paths[1] == ((1, 2),) and result.plan.costs == (4, 0, 4)  # robot 3 went round it
    assert plan_faults(scenario, result.plan) == []


def test_cbs_may_move_it_aside_when_that_costs_no_more():
    # robot 2 steps aside and back (cost 2) so that robot 3 goes straight (2): 4 + 2 + 2 = 4 + 0 + 4
    scenario = make_scenario(GRID, ROBOTS)
    result = CBSPipeline(time_limit_s=5).run(scenario, RunContext(agent=None))
    assert result.success and result.plan.sum_of_costs == 8
    assert result.plan.paths[1][0] == result.plan.paths[1][-1] == (1, 2)
    assert plan_faults(scenario, result.plan) == []


def test_learned_stage_one_gives_the_one_cell_path_without_training():
    problem = PlanningProblem.from_scenario(make_scenario(GRID, ROBOTS))
    individual = learn_individual_paths(problem, [1], RunContext(agent=None))
    assert individual.paths == {1: ((1, 2),)} and individual.report.env_steps == 0


def test_the_validator_accepts_the_one_cell_path_and_sees_others_run_into_it():
    scenario = make_scenario(GRID, ROBOTS)
    through = Plan.from_lists([[(0, c) for c in range(5)], [(1, 2)], [(0, 2), (1, 2), (2, 2)]])
    assert plan_faults(scenario, through) == ["robots 2 and 3: vertex conflict at step 1 in [1, 2]"]


def test_the_tracker_keeps_such_a_robot_in_place():
    from dcte_sb3.tracker import track_plan

    scenario = make_scenario(GRID, ROBOTS)
    plan = DCTEPipeline(astar_individual_paths, replan_prioritized).run(scenario, RunContext(agent=None)).plan
    assert plan.paths[1] == ((1, 2),)
    execution, record = track_plan(PlanningProblem.from_scenario(scenario), plan)
    assert execution.success and record.success
    assert record.robots[1].reached_goal and record.robots[1].time_to_goal_s == 0.0
    assert record.robot_robot_contacts == record.robot_obstacle_contacts == 0
