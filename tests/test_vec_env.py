import copy

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

from dcte_sb3 import PERDQN
from dcte_sb3.envs import (
    GoalConditionedGridEnv,
    GridDummyVecEnv,
    JointActionGridEnv,
    SingleRobotGridEnv,
    SpaceTimeReservations,
    make_grid_vec_env,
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


def crowded_joint_env(**options):
    """Three robots on a small open grid with reservations: clashes, undone moves and swaps."""
    grid = np.zeros((4, 4), dtype=bool)
    grid[1, 1] = True
    reservations = SpaceTimeReservations.from_paths([[(3, 0), (3, 1), (2, 1), (2, 2), (2, 3)]], grid.shape)
    settings = dict(
        observation="window",
        time_feature=True,
        reservations=reservations,
        reward_shaping=True,
        max_episode_steps=9,
        leave_goal_rewards=[-3.0, 0.0, -1.0],
        return_to_start_reward=0.0,
    )
    settings.update(options)
    return JointActionGridEnv(grid, [(0, 0), (0, 3), (3, 3)], [(0, 3), (0, 0), (0, 2)], **settings)


def exploring_single_env():
    grid = np.zeros((5, 5), dtype=bool)
    grid[2, :4] = True
    return SingleRobotGridEnv(grid, (0, 0), (4, 0), observation="cell", exploring_starts=0.9, reward_shaping=True)


BATCHED_ENVS = {
    "joint, window, reservations": joint_env,
    "single, cell": single_env,
    "single, exploring starts": exploring_single_env,
    "three robots, parked": lambda: crowded_joint_env(park_at_goal=True),
    "three robots, terminate on collision": lambda: crowded_joint_env(terminate_on_collision=True, park_at_goal=False),
    "three robots, terminate on hit, onehot": lambda: crowded_joint_env(
        terminate_on_hit=True, park_at_goal=False, terminate_on_collision=False, observation="onehot"
    ),
    "three robots, relative, no shaping": lambda: crowded_joint_env(
        observation="relative", reward_shaping=False, park_at_goal=False, terminate_on_collision=False
    ),
}


def without_episode_records(infos):
    """The infos without Monitor's and VecMonitor's episode records (compared apart)."""
    return [{key: value for key, value in info.items() if key != "episode"} for info in infos]


@pytest.mark.parametrize("make_env", list(BATCHED_ENVS.values()), ids=list(BATCHED_ENVS))
def test_batched_vec_env_steps_as_dummy_vec_env(make_env):
    ours = make_grid_vec_env(make_env, n_envs=4, seed=3)
    theirs = make_vec_env(make_env, n_envs=4, seed=3, vec_env_cls=DummyVecEnv)
    assert ours.venv.batched
    assert same(ours.reset(), theirs.reset())
    rng = np.random.default_rng(1)
    episodes, collisions = 0, 0
    for _ in range(300):
        actions = rng.integers(0, ours.action_space.n, size=4)
        (obs, rewards, dones, infos), (obs2, rewards2, dones2, infos2) = ours.step(actions), theirs.step(actions)
        assert same(obs, obs2) and same(rewards, rewards2) and same(dones, dones2)
        assert obs.dtype == obs2.dtype and rewards.dtype == rewards2.dtype
        assert same(without_episode_records(infos), without_episode_records(infos2))
        for info, info2 in zip(infos, infos2, strict=True):
            assert ("episode" in info) == ("episode" in info2)
            if "episode" in info:
                assert info["episode"]["l"] == info2["episode"]["l"]
                assert info["episode"]["r"] == pytest.approx(info2["episode"]["r"], abs=1e-5)
        episodes += int(dones.sum())
        collisions += sum(int(info["collided"].any()) for info in infos)
    assert episodes > 8 and collisions > 8, "the steps should cross episode ends and collisions"
    # each env's own state follows the batch, as a DummyVecEnv's would
    assert same(ours.get_attr("positions"), theirs.get_attr("positions"))
    assert same(ours.get_attr("t"), theirs.get_attr("t"))


def test_batched_vec_env_steps_other_envs_one_by_one():
    ours = make_grid_vec_env(goal_conditioned_env, n_envs=2, seed=0)
    assert not ours.venv.batched
    theirs = make_vec_env(goal_conditioned_env, n_envs=2, seed=0, vec_env_cls=DummyVecEnv)
    assert same(ours.reset(), theirs.reset())
    for action in [0, 1, 2, 3, 0, 0, 1]:
        assert same(ours.step(np.array([action, 3 - action]))[:3], theirs.step(np.array([action, 3 - action]))[:3])


def test_batched_vec_env_refuses_an_action_out_of_range():
    env = make_grid_vec_env(joint_env, n_envs=2, seed=0)
    env.reset()
    with pytest.raises(ValueError, match="action 25 is not in Discrete"):
        env.step(np.array([0, 25]))


def test_a_training_on_the_batched_env_makes_the_same_model_as_on_dummy_vec_env():
    def trained_parameters(env):
        model = PERDQN(
            "MlpPolicy",
            env,
            learning_starts=40,
            train_freq=4,
            gradient_steps=2,
            batch_size=16,
            buffer_size=1_000,
            target_update_interval=100,
            policy_kwargs={"net_arch": [16]},
            seed=0,
        )
        model.learn(800)
        return th.cat([parameter.detach().ravel() for parameter in model.policy.parameters()])

    batched = trained_parameters(make_grid_vec_env(joint_env, n_envs=4, seed=0))
    one_by_one = trained_parameters(make_vec_env(joint_env, n_envs=4, seed=0, vec_env_cls=DummyVecEnv))
    assert th.equal(batched, one_by_one)
