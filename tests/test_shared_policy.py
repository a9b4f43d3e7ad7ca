"""Stage 1 by one shared goal-conditioned policy per map, kept on disk."""

import numpy as np
import pytest

from dcte_sb3.config import load_group_config
from dcte_sb3.envs import GoalConditionedGridEnv
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.shared_policy import learn_shared_policy_paths
from dcte_sb3.world import make_scenario

GRID = np.zeros((4, 6), dtype=bool)
GRID[1:3, 2] = True
ROBOTS = [((0, 0), (3, 5)), ((3, 0), (0, 5)), ((2, 1), (1, 4)), ((0, 3), (0, 3))]
SMALL = {"policy": "MultiInputPolicy", "policy_kwargs": {"net_arch": [64]}, "buffer_size": 20000}


@pytest.fixture
def agent():
    agent = load_group_config("agent", "tuned")
    agent.single_robot_timesteps, agent.single_robot_timesteps_per_step = 6000, 0  # fallback budget
    return agent


def shared(problem, agent, cache_dir, timesteps=16000, **kwargs):
    context = RunContext(agent=agent, seed=kwargs.pop("seed", 0))
    return learn_shared_policy_paths(
        problem, range(problem.n_robots), context, timesteps=timesteps, cache_dir=str(cache_dir), model=SMALL, **kwargs
    )


@pytest.mark.slow
def test_a_second_run_on_the_same_map_trains_nothing_and_gives_the_same_paths(tmp_path, agent):
    scenario = make_scenario(GRID, ROBOTS)
    problem = PlanningProblem.from_scenario(scenario)
    first = shared(problem, agent, tmp_path)
    assert first.report.details["shared_policy"]["trained"] and first.report.env_steps >= 16000
    assert first.report.details["planner"] == "shared_per_dqn"
    # another run seed, and a replan after an event: the map's policy is found again
    again = shared(problem, agent, tmp_path, seed=7)
    assert not again.report.details["shared_policy"]["trained"] and again.paths == first.paths
    blocked = GRID.copy()
    blocked[3, 3] = True
    after_event = PlanningProblem(blocked, problem.starts, problem.goals, base_grid=GRID)
    assert not shared(after_event, agent, tmp_path).report.details["shared_policy"]["trained"]
    assert len(list(tmp_path.glob("*.zip"))) == 1
    # which robots came from where is on record, and together they are every robot
    details = first.report.details
    assert sorted(details["from_shared_policy"] + details["own_training"]) == [1, 2, 3, 4]
    paths = tuple(first.paths[r] for r in range(4))
    assert not any("starts at" in f or "not its goal" in f or "jump" in f for f in plan_faults(scenario, Plan(paths)))


@pytest.mark.slow
def test_a_changed_map_or_agent_config_trains_a_new_policy(tmp_path, agent):
    problem = PlanningProblem.from_scenario(make_scenario(GRID, ROBOTS))
    shared(problem, agent, tmp_path, timesteps=2000)
    other_map = GRID.copy()
    other_map[0, 5] = True
    moved = PlanningProblem.from_scenario(make_scenario(other_map, [((0, 0), (3, 5))]))
    assert shared(moved, agent, tmp_path, timesteps=2000, fallback=False).report.details["shared_policy"]["trained"]
    agent.model.learning_rate = 0.0005
    assert shared(problem, agent, tmp_path, timesteps=2000).report.details["shared_policy"]["trained"]
    assert len(list(tmp_path.glob("*.zip"))) == 3


def test_robots_the_policy_fails_fall_back_to_their_own_training(tmp_path, agent):
    problem = PlanningProblem.from_scenario(make_scenario(GRID, ROBOTS))
    # 200 steps, before learning starts: an untrained policy, which misses most goals
    result = shared(problem, agent, tmp_path, timesteps=200)
    details = result.report.details
    own = details["own_training"]
    assert own and 4 in details["from_shared_policy"] and result.paths[3] == ((0, 3),)  # parked: no path to learn
    assert sorted(own + details["from_shared_policy"]) == [1, 2, 3, 4]
    assert sorted(map(int, details["robots"])) == own and not result.failed  # each trained alone
    without = shared(problem, agent, tmp_path, timesteps=200, fallback=False)
    assert [robot + 1 for robot in without.failed] == own and not without.report.success


def test_the_goal_conditioned_env_takes_a_task_or_draws_one():
    env = GoalConditionedGridEnv(GRID, reward_shaping=True)
    observation, _ = env.reset(options={"start": (0, 0), "goal": (3, 5)})
    assert observation["cell"] == 0 and observation["goal_offset"].tolist() == [1.0, 1.0]
    assert env.max_episode_steps == 2 * 8 + 10
    tasks = {tuple(map(tuple, (env.starts[0], env.goals[0]))) for _ in range(20) if env.reset()}
    assert len(tasks) > 10 and all(start != goal for start, goal in tasks)
    with pytest.raises(ValueError, match="not a free cell"):
        env.reset(options={"start": (1, 2), "goal": (0, 0)})
