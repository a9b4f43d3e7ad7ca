import csv

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure

from dcte_sb3 import (
    PERDQN,
    PrioritizedDictReplayBuffer,
    PrioritizedNStepReplayBuffer,
    PrioritizedReplayBuffer,
    SingleRobotGridEnv,
)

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
    for step in range(1, env.unwrapped.max_episode_steps + 1):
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


class DictObservation(gym.ObservationWrapper):
    """The grid env's cell index and goal offset as a Dict observation (MultiInputPolicy)."""

    def __init__(self, env):
        super().__init__(env)
        cells = env.unwrapped.grid.size
        self.observation_space = gym.spaces.Dict(
            {"cell": gym.spaces.Discrete(cells), "offset": gym.spaces.Box(-1.0, 1.0, (2,), np.float32)}
        )

    def observation(self, observation):
        position = self.env.unwrapped.positions[0]
        goal = self.env.unwrapped.goals[0]
        return {"cell": int(observation), "offset": ((goal - position) / 4).astype(np.float32)}


@pytest.mark.parametrize(
    ("kwargs", "buffer_class"),
    [
        ({"n_steps": 3}, PrioritizedNStepReplayBuffer),
        (
            {"optimize_memory_usage": True, "replay_buffer_kwargs": {"handle_timeout_termination": False}},
            PrioritizedReplayBuffer,
        ),
        ({"policy": "MultiInputPolicy"}, PrioritizedDictReplayBuffer),
    ],
    ids=["n-step", "optimize_memory_usage", "dict"],
)
def test_every_sb3_buffer_layout_gets_its_prioritized_twin_and_learns(kwargs, buffer_class):
    kwargs = dict(kwargs)
    policy = kwargs.pop("policy", "MlpPolicy")
    wrap = DictObservation if policy == "MultiInputPolicy" else (lambda env: env)
    env = make_vec_env(lambda: wrap(make_env(observation="cell", reward_shaping=True)), n_envs=8, seed=0)
    model = PERDQN(policy, env, seed=0, **(HYPERPARAMETERS | {"gradient_steps": 4}), **kwargs)
    assert type(model.replay_buffer) is buffer_class
    if "n_steps" in kwargs:
        assert model.replay_buffer.n_steps == 3 and model.replay_buffer.gamma == model.gamma
    model.learn(8_000)
    assert greedy_path_length(model, wrap(make_env(observation="cell"))) == 8


def test_n_step_with_dict_observations_is_refused_as_in_sb3():
    env = make_vec_env(lambda: DictObservation(make_env(observation="cell")), n_envs=2)
    with pytest.raises(ValueError, match="not supported for Dict"):
        PERDQN("MultiInputPolicy", env, n_steps=3, **HYPERPARAMETERS)


# --- the prioritized loss, step by step ----------------------------------------------------


def _model_with_batch(weights, rewards, seed=0):
    """A PERDQN whose buffer always returns one fixed batch of two transitions."""
    model = PERDQN("MlpPolicy", vec_env(n_envs=1), seed=seed, **(HYPERPARAMETERS | {"learning_starts": 0}))
    model.set_logger(configure(None, []))
    env = make_env()
    obs, _ = env.reset(seed=0)
    next_obs, *_ = env.step(3)
    buffer = model.replay_buffer
    for _ in range(2):
        buffer.add(obs[None], next_obs[None], np.array([[3]]), np.array([0.0]), np.array([0.0]), [{}])
    batch = buffer.sample(2)._replace(
        observations=th.as_tensor(np.stack([obs, obs])),
        next_observations=th.as_tensor(np.stack([next_obs, next_obs])),
        actions=th.tensor([[3], [1]]),
        rewards=th.tensor(rewards, dtype=th.float32).reshape(-1, 1),
        dones=th.zeros(2, 1),
        weights=th.tensor(weights, dtype=th.float32).reshape(-1, 1),
        indices=np.array([0, 1]),
    )
    buffer.sample_batches = lambda batch_size, n_batches, env=None: [batch] * n_batches
    return model, batch


def _parameters_after_one_step(weights, rewards):
    model, _ = _model_with_batch(weights, rewards)
    model.train(gradient_steps=1, batch_size=2)
    return th.cat([p.detach().ravel() for p in model.q_net.parameters()])


def test_a_zero_weight_sample_contributes_no_gradient():
    # the second sample's reward differs between the runs: with weight 0 it must not matter
    reference = _parameters_after_one_step([1.0, 0.0], [0.5, 0.0])
    assert th.equal(reference, _parameters_after_one_step([1.0, 0.0], [0.5, 7.0]))
    # and with a positive weight it does (so the comparison above can fail)
    assert not th.equal(
        _parameters_after_one_step([1.0, 0.5], [0.5, 0.0]), _parameters_after_one_step([1.0, 0.5], [0.5, 7.0])
    )


def test_written_back_priorities_are_the_batchs_own_td_errors():
    model, batch = _model_with_batch([1.0, 1.0], [0.5, -2.0])
    buffer = model.replay_buffer
    with th.no_grad():
        q = model.q_net(batch.observations).gather(1, batch.actions).ravel()
        target = batch.rewards.ravel() + model.gamma * model.q_net_target(batch.next_observations).max(dim=1).values
    model.train(gradient_steps=1, batch_size=2)
    expected = (np.abs((target - q).numpy()) + buffer.epsilon) ** buffer.alpha
    np.testing.assert_allclose(buffer.tree.priorities[:2], expected, rtol=1e-5)


def test_priorities_are_written_back_after_each_draw_of_batches_per_draw_batches(tmp_path):
    model = PERDQN("MlpPolicy", vec_env(n_envs=1), seed=0, batches_per_draw=4, **HYPERPARAMETERS)
    model.learn(200)
    buffer = model.replay_buffer
    draws, writes = [], []
    sample_batches, update_priorities = buffer.sample_batches, buffer.update_priorities
    buffer.sample_batches = lambda batch_size, n, env=None: draws.append(n) or sample_batches(batch_size, n, env)
    buffer.update_priorities = lambda indices, errors: writes.append(len(indices)) or update_priorities(indices, errors)
    before = buffer.tree.priorities.copy()
    model.train(gradient_steps=10, batch_size=8)
    assert draws == [4, 4, 2] and writes == [32, 32, 16]
    assert not np.array_equal(before, buffer.tree.priorities)
    model.save(tmp_path / "model.zip")
    assert PERDQN.load(tmp_path / "model.zip").batches_per_draw == 4
    with pytest.raises(ValueError, match="batches_per_draw must be at least 1"):
        PERDQN("MlpPolicy", vec_env(n_envs=1), batches_per_draw=0)


def test_beta_reaches_final_beta_at_the_end_of_the_budget():
    model = PERDQN(
        "MlpPolicy",
        vec_env(n_envs=2),
        seed=0,
        replay_buffer_kwargs={"beta0": 0.4, "final_beta": 0.9},
        **HYPERPARAMETERS,
    )
    model.learn(1_000)
    assert model.replay_buffer.beta == pytest.approx(0.9)


def test_beta_is_annealed_over_the_budget_so_an_early_stop_ends_below_final_beta():
    from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes

    model = PERDQN("MlpPolicy", vec_env(n_envs=1), seed=0, **HYPERPARAMETERS)
    model.learn(100_000, callback=StopTrainingOnMaxEpisodes(max_episodes=20))
    assert model.num_timesteps < 100_000
    progress = model.num_timesteps / 100_000
    assert model.replay_buffer.beta == pytest.approx(0.4 + 0.6 * progress, abs=0.01)


# --- QR-DQN on the same prioritized replay --------------------------------------------------


def test_per_qrdqn_loss_is_sb3_contribs_quantile_loss_per_sample():
    from sb3_contrib.common.utils import quantile_huber_loss

    from dcte_sb3 import PERQRDQN

    model = PERQRDQN("MlpPolicy", vec_env(), seed=0, policy_kwargs={"n_quantiles": 8}, learning_starts=0)
    model.learn(200)
    batch = model.replay_buffer.sample(16)
    per_sample, priorities = model._per_sample_loss(batch, model.gamma)
    with th.no_grad():
        next_quantiles = model.quantile_net_target(batch.next_observations)
        greedy = next_quantiles.mean(dim=1, keepdim=True).argmax(dim=2, keepdim=True).expand(16, 8, 1)
        target = batch.rewards + (1 - batch.dones) * model.gamma * next_quantiles.gather(2, greedy).squeeze(2)
        current = model.quantile_net(batch.observations).gather(2, batch.actions[..., None].expand(16, 8, 1)).squeeze(2)
        reference = quantile_huber_loss(current, target, sum_over_quantiles=True)
    assert per_sample.shape == batch.weights.shape == (16, 1) and th.allclose(per_sample.mean(), reference)
    assert th.equal(priorities, per_sample.detach())


def test_per_qrdqn_weights_its_loss_and_with_a_plain_buffer_is_qrdqn():
    from sb3_contrib import QRDQN

    from dcte_sb3 import PERQRDQN

    parameters = []
    for algorithm, kwargs in ((QRDQN, {}), (PERQRDQN, {"replay_buffer_class": ReplayBuffer})):
        model = algorithm("MlpPolicy", vec_env(n_envs=2), seed=3, policy_kwargs={"n_quantiles": 8}, **kwargs)
        model.learn(600)
        parameters.append(th.cat([p.detach().ravel() for p in model.policy.parameters()]))
    assert th.equal(*parameters)
    model = PERQRDQN("MlpPolicy", vec_env(), seed=0, policy_kwargs={"n_quantiles": 8})
    assert isinstance(model.replay_buffer, PrioritizedReplayBuffer)
