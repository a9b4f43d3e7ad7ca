import csv

import numpy as np
import pytest
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure

from dcte_sb3 import PERDQN, PrioritizedReplayBuffer, SingleRobotGridEnv

GRID = np.zeros((5, 5), dtype=bool)
GRID[1:4, 2] = True

HYPERPARAMETERS = dict(
    learning_rate=1e-3,
    buffer_size=5_000,
    learning_starts=100,
    batch_size=32,
    gamma=0.9,
    train_freq=4,
    target_update_interval=200,
    exploration_fraction=0.3,
    exploration_final_eps=0.05,
    policy_kwargs=dict(net_arch=[64]),
)


def make_env(**options):
    return SingleRobotGridEnv(GRID, (2, 0), (2, 4), **options)


def vec_env(n_envs=4, seed=0):
    return make_vec_env(lambda: make_env(reward_shaping=True), n_envs=n_envs, seed=seed)


def greedy_path_length(model, env):
    obs, _ = env.reset(seed=0)
    for step in range(1, env.max_episode_steps + 1):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return step if info["is_success"] else None
    return None


def test_per_is_the_default_buffer():
    model = PERDQN("MlpPolicy", vec_env(), **HYPERPARAMETERS)
    assert isinstance(model.replay_buffer, PrioritizedReplayBuffer)
    assert model.replay_buffer.n_envs == 4


def test_with_a_plain_buffer_it_is_exactly_dqn():
    parameters = []
    for algorithm, kwargs in ((DQN, {}), (PERDQN, {"replay_buffer_class": ReplayBuffer})):
        model = algorithm("MlpPolicy", vec_env(n_envs=2), seed=3, **HYPERPARAMETERS, **kwargs)
        model.learn(1_000)
        parameters.append([p.detach().clone() for p in model.policy.parameters()])
    for dqn_parameter, per_parameter in zip(*parameters):
        assert th.equal(dqn_parameter, per_parameter)


def test_per_changes_training():
    parameters = []
    for kwargs in ({"replay_buffer_class": ReplayBuffer}, {}):
        model = PERDQN("MlpPolicy", vec_env(n_envs=2), seed=3, **HYPERPARAMETERS, **kwargs)
        model.learn(1_000)
        parameters.append(th.cat([p.detach().ravel() for p in model.policy.parameters()]))
    assert not th.equal(*parameters)


@pytest.mark.slow
def test_per_dqn_learns_the_shortest_path():
    # one gradient step per 8 transitions: with 8 envs, train_freq=4 and gradient_steps=4
    model = PERDQN("MlpPolicy", vec_env(n_envs=8), seed=0, **(HYPERPARAMETERS | {"gradient_steps": 4}))
    model.learn(8_000)
    assert greedy_path_length(model, make_env()) == 8  # around the wall: 2 up/down + 4 across + 2 back


def test_logs_beta_priority_and_td_error(tmp_path):
    model = PERDQN("MlpPolicy", vec_env(), seed=0, **HYPERPARAMETERS)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(2_000, log_interval=1)
    with open(tmp_path / "progress.csv") as handle:
        rows = [row for row in csv.DictReader(handle) if row.get("train/beta")]
    assert rows, "no training rows were logged"
    betas = [float(row["train/beta"]) for row in rows]
    assert betas == sorted(betas) and 0.4 <= betas[0] < betas[-1] <= 1.0
    assert all(float(row["train/mean_priority"]) > 0 for row in rows)
    assert all(float(row["train/td_error"]) >= 0 for row in rows)
    assert "train/loss" in rows[-1]


def test_save_and_load_round_trip(tmp_path):
    model = PERDQN("MlpPolicy", vec_env(), seed=0, replay_buffer_kwargs={"alpha": 0.7}, **HYPERPARAMETERS)
    model.learn(1_000)
    model.save(tmp_path / "model.zip")
    model.save_replay_buffer(tmp_path / "buffer.pkl")

    loaded = PERDQN.load(tmp_path / "model.zip", env=vec_env())
    assert loaded.replay_buffer_class is PrioritizedReplayBuffer
    assert loaded.replay_buffer_kwargs == {"alpha": 0.7}
    obs = np.stack([make_env().reset(seed=0)[0]] * 3)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])

    loaded.load_replay_buffer(tmp_path / "buffer.pkl")
    assert isinstance(loaded.replay_buffer, PrioritizedReplayBuffer)
    np.testing.assert_array_equal(loaded.replay_buffer.tree.priorities, model.replay_buffer.tree.priorities)
    assert loaded.replay_buffer.max_priority == model.replay_buffer.max_priority
    loaded.learn(200, reset_num_timesteps=False)  # training continues from the loaded buffer


def test_n_step_returns_are_refused():
    with pytest.raises(ValueError, match="n_steps=1"):
        PERDQN("MlpPolicy", vec_env(), n_steps=3, **HYPERPARAMETERS)
