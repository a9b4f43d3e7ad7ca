"""HindsightGoalGridEnv: the goal-conditioned task in the form SB3's HerReplayBuffer needs."""

import numpy as np
import pytest
from stable_baselines3 import DQN, HerReplayBuffer
from stable_baselines3.common.env_checker import check_env

from dcte_sb3.envs import HindsightGoalGridEnv

GRID = np.zeros((4, 6), dtype=bool)
GRID[1:3, 2] = True


def test_it_passes_sb3s_goal_env_checks():
    # check_env compares compute_reward with the step rewards of a GoalEnv
    check_env(HindsightGoalGridEnv(GRID))


def test_step_rewards_are_the_papers_and_compute_reward_gives_them_back():
    env = HindsightGoalGridEnv(GRID, terminate_on_collision=False)
    observation, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (0, 2)})
    scale = np.array([3, 5])
    np.testing.assert_allclose(observation["achieved_goal"] * scale, [0, 0])
    np.testing.assert_allclose(observation["desired_goal"] * scale, [0, 2])
    steps = [(0, -1.0, False), (3, 0.0, False), (2, -1.0, False), (3, 0.0, False), (3, 1.0, True)]
    for action, expected, done in steps:  # up: wall; right; left: back to start; right; right: goal
        observation, reward, terminated, _, info = env.step(action)
        assert (reward, terminated) == (expected, done)
        recomputed = env.compute_reward(observation["achieved_goal"], observation["desired_goal"], info)
        assert float(recomputed) == reward


def test_compute_reward_relabels_batches_with_their_infos():
    env = HindsightGoalGridEnv(GRID)
    scale = np.array([3.0, 5.0])
    achieved = np.array([[0, 1], [3, 5], [2, 0]]) / scale
    desired = np.array([[0, 1], [0, 1], [2, 0]]) / scale
    infos = np.array([{"move_reward": 0.0}, {"move_reward": -1.0}, {}], dtype=object)
    np.testing.assert_array_equal(env.compute_reward(achieved, desired, infos), [1.0, -1.0, 1.0])
    relabelled = np.array([[3, 5], [3, 5], [0, 0]]) / scale
    np.testing.assert_array_equal(env.compute_reward(achieved, relabelled, [{}] * 3), [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="2 info dicts for 3 goals"):
        env.compute_reward(achieved, desired, [{}, {}])


def test_shaping_is_refused():
    with pytest.raises(ValueError, match="no reward_shaping"):
        HindsightGoalGridEnv(GRID, reward_shaping=True)


def test_her_relabelling_turns_missed_goals_into_rewards():
    env = HindsightGoalGridEnv(GRID)
    model = DQN(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future", "copy_info_dict": True},
        learning_starts=10_000,  # collect only
        exploration_initial_eps=1.0,
        exploration_final_eps=1.0,
        seed=0,
    )
    model.learn(600)
    buffer = model.replay_buffer
    stored = buffer.rewards[: buffer.size()].ravel()
    batch = buffer.sample(512)
    assert (batch.rewards == 1).float().mean().item() > 2 * (stored == 1).mean()
    assert set(np.unique(batch.rewards.numpy())) <= {-1.0, 0.0, 1.0}
