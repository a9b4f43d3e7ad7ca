"""The PettingZoo ParallelEnv: PettingZoo's own API and seed tests, and agreement with the joint env."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from dcte_sb3.envs import JointActionGridEnv, SpaceTimeReservations, encode_joint_action, parallel_env
from dcte_sb3.world import load_scenario


def paper3_env(**options):
    scenario = load_scenario("paper3")
    return parallel_env(scenario.grid, [r.start for r in scenario.robots], [r.goal for r in scenario.robots], **options)


def reserved_corridor(**options):
    """Two robots in a 3 x 5 room, and a confirmed robot crossing their way from t = 0 to 4."""
    grid = np.zeros((3, 5), dtype=bool)
    confirmed = [[(2, 4), (2, 3), (1, 3), (1, 2), (1, 1), (0, 1)]]
    reservations = SpaceTimeReservations.from_paths(confirmed, grid.shape)
    return parallel_env(grid, [(0, 0), (0, 4)], [(2, 0), (2, 2)], reservations=reservations, **options)


@pytest.mark.parametrize("observation", ["onehot", "window", "cell", "relative"])
def test_pettingzoo_parallel_api_and_seed_tests_pass_on_paper3(observation):
    parallel_api_test(paper3_env(observation=observation), num_cycles=300)
    parallel_seed_test(lambda: paper3_env(observation=observation))


def test_pettingzoo_parallel_api_and_seed_tests_pass_with_reservations():
    parallel_api_test(reserved_corridor(observation="window", time_feature=True), num_cycles=300)
    parallel_seed_test(lambda: reserved_corridor(observation="window", time_feature=True))


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"observation": "window", "reward_shaping": True, "shaping_gamma": 0.9},
        {"observation": "cell", "park_at_goal": False, "terminate_on_collision": False},
        {"time_feature": True, "reward_shaping": True, "terminate_on_collision": False},
    ],
)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_same_actions_give_the_same_trajectory_and_summed_rewards_as_the_joint_env(options, seed):
    for make in (paper3_env, reserved_corridor):
        env = make(**options)
        core = env.core
        joint = JointActionGridEnv(core.grid, core.starts, core.goals, reservations=core.reservations, **options)
        observations, _ = env.reset(seed=seed)
        joint_observation, _ = joint.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(60):
            # Agents that have terminated alone are parked: in the joint env their digit is a stop.
            moves = [int(rng.integers(5)) if agent in env.agents else 4 for agent in env.possible_agents]
            observations, rewards, terminations, truncations, infos = env.step(
                {agent: moves[i] for i, agent in enumerate(env.possible_agents) if agent in env.agents}
            )
            joint_observation, joint_reward, terminated, truncated, joint_info = joint.step(encode_joint_action(moves))
            assert np.array_equal(env.core.positions, joint.positions)
            assert sum(rewards.values()) == pytest.approx(joint_reward)
            per_robot = joint.encoder.encode_per_robot(joint.positions, joint.t)
            for agent, observation in observations.items():
                assert np.array_equal(observation, per_robot[env.possible_agents.index(agent)])
                assert infos[agent]["collided"] == bool(joint_info["collided"][env.possible_agents.index(agent)])
            if terminated or truncated:
                assert env.agents == [] and all(terminations[a] or truncations[a] for a in terminations)
                break
            assert not any(truncations.values())


def test_a_parked_robot_terminates_alone_and_keeps_its_cell():
    grid = np.zeros((1, 4), dtype=bool)
    env = parallel_env(grid, [(0, 0), (0, 2)], [(0, 1), (0, 3)])
    env.reset(seed=0)
    _, rewards, terminations, _, _ = env.step({"robot_1": 4, "robot_2": 3})  # robot 2 reaches its goal
    assert terminations == {"robot_1": False, "robot_2": True} and rewards["robot_2"] == 1.0
    assert env.agents == ["robot_1"]
    _, rewards, terminations, _, _ = env.step({"robot_1": 3})
    assert terminations == {"robot_1": True} and rewards == {"robot_1": 1.0} and env.agents == []
    assert env.core.positions.tolist() == [[0, 1], [0, 3]]


def test_bad_actions_are_refused_clearly():
    env = paper3_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="no action for live agents robot_3"):
        env.step({"robot_1": 0, "robot_2": 0})
    with pytest.raises(ValueError, match="not in Discrete"):
        env.step({"robot_1": 0, "robot_2": 0, "robot_3": 5})
    with pytest.raises(ValueError, match="not live: robot_9"):
        env.step({"robot_1": 0, "robot_2": 0, "robot_3": 0, "robot_9": 0})


def test_render_and_state_show_every_robot():
    env = paper3_env(render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape[:2] == (10 * 12, 10 * 12)
    assert env.state().shape == env.core.observation_space.shape
