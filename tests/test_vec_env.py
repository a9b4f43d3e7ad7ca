import copy

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

from dcte_sb3.envs import (
    GoalConditionedGridEnv,
    GridDummyVecEnv,
    JointActionGridEnv,
    SingleRobotGridEnv,
    SpaceTimeReservations,
)


def joint_env():
    grid = np.zeros((4, 5), dtype=bool)
    grid[1, 1:4] = True
    reservations = SpaceTimeReservations.from_paths([[(3, 4), (3, 3), (3, 2), (2, 2)]], grid.shape)
    return JointActionGridEnv(
        grid,
        [(0, 0), (0, 4)],
        [(0, 4), (0, 0)],
        observation="window",
        time_feature=True,
        reservations=reservations,
        reward_shaping=True,
        park_at_goal=False,
        terminate_on_collision=False,
        max_episode_steps=12,
    )


def single_env():
    return SingleRobotGridEnv(np.zeros((3, 4), dtype=bool), (0, 0), (2, 3), observation="cell", max_episode_steps=8)


def goal_conditioned_env():
    grid = np.zeros((5, 5), dtype=bool)
    grid[2, 1:4] = True
    return GoalConditionedGridEnv(grid)


def same(a, b) -> bool:
    if isinstance(a, dict):
        # Monitor's episode record holds its wall time ("t"), which differs between two runs
        keys = a.keys() - {"t"} if "l" in a else a.keys()
        return a.keys() == b.keys() and all(same(a[key], b[key]) for key in keys)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray | np.generic):
        return np.array_equal(a, b)
    return a == b


@pytest.mark.parametrize("make_env", [joint_env, single_env, goal_conditioned_env])
def test_grid_vec_env_steps_as_dummy_vec_env_and_returned_infos_stay_as_they_were(make_env):
    ours = make_vec_env(make_env, n_envs=3, seed=5, vec_env_cls=GridDummyVecEnv)
    theirs = make_vec_env(make_env, n_envs=3, seed=5, vec_env_cls=DummyVecEnv)
    assert same(ours.reset(), theirs.reset())
    rng = np.random.default_rng(0)
    returned, snapshots, episodes_ended = [], [], 0
    for _ in range(200):
        actions = rng.integers(0, ours.action_space.n, size=3)
        step, expected = ours.step(actions), theirs.step(actions)
        assert same(step, expected)
        returned.append(step[3])
        snapshots.append(copy.deepcopy(step[3]))
        episodes_ended += int(step[2].sum())
    assert episodes_ended > 3, "the steps should cross episode ends (terminal observations, resets)"
    assert any("terminal_observation" in info for infos in returned for info in infos)
    # what the learner was handed is not changed by the later steps
    assert same(returned, snapshots)
