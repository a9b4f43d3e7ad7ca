"""EmbeddingMlpPolicy: MlpPolicy's network on cell indices, without the one-hot vectors."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env

from dcte_sb3 import PERDQN
from dcte_sb3.envs import scenario_env
from dcte_sb3.rl.embedding import CellEmbedding, EmbeddingQNetwork


def _pair(make_env, net_arch, seed=3, **kwargs):
    """The same model under both policies, each on an env of its own from ``make_env``."""
    return tuple(
        PERDQN(policy, make_env(), seed=seed, policy_kwargs={"net_arch": net_arch}, **kwargs)
        for policy in ("MlpPolicy", "EmbeddingMlpPolicy")
    )


@pytest.mark.parametrize("net_arch", [[16], [16, 8]])
def test_it_starts_from_mlp_policys_values_on_every_cell(paper3, net_arch):
    env = scenario_env(paper3, "single", 0, observation="cell")
    mlp, embedding = _pair(lambda: env, net_arch)
    assert isinstance(embedding.q_net, EmbeddingQNetwork) and isinstance(
        embedding.q_net.features_extractor, CellEmbedding
    )
    cells = th.arange(env.observation_space.n)[:, None]
    with th.no_grad():
        np.testing.assert_array_equal(mlp.q_net(cells).numpy(), embedding.q_net(cells).numpy())
        np.testing.assert_array_equal(mlp.q_net_target(cells).numpy(), embedding.q_net_target(cells).numpy())


def test_multidiscrete_cells_sum_one_lookup_per_robot_as_linear_does_on_concatenated_one_hots(paper3):
    env = scenario_env(paper3, "joint", observation="cell")
    assert isinstance(env.observation_space, spaces.MultiDiscrete)
    mlp, embedding = _pair(lambda: env, [16])
    observations = th.as_tensor(np.array([env.observation_space.sample() for _ in range(64)]))
    with th.no_grad():
        np.testing.assert_allclose(mlp.q_net(observations).numpy(), embedding.q_net(observations).numpy(), atol=1e-6)


def test_it_trains_as_mlp_policy_does(paper3):
    """Same seed, same rollouts and batches: the values stay the same through training (up to float
    summation order), so the speed-up changes nothing that is learned."""
    make = lambda: scenario_env(paper3, "single", 2, observation="cell", reward_shaping=True)  # noqa: E731
    models = []
    for policy in ("MlpPolicy", "EmbeddingMlpPolicy"):
        # built and trained one after the other: DQN's exploration draws from numpy's global RNG,
        # which building a model reseeds
        env = make_vec_env(make, n_envs=4, seed=0)
        model = PERDQN(policy, env, seed=3, policy_kwargs={"net_arch": [32]}, learning_starts=100, gradient_steps=2)
        models.append(model.learn(2000))
    cells = th.arange(100)[:, None]
    with th.no_grad():
        mlp, embedding = (model.q_net(cells).numpy() for model in models)
    assert models[0].num_timesteps == models[1].num_timesteps == 2000
    assert np.abs(mlp).max() > 0.1  # it learned something
    np.testing.assert_allclose(mlp, embedding, atol=1e-5)


def test_save_and_load_keep_its_layers(paper3, tmp_path):
    env = scenario_env(paper3, "single", 0, observation="cell")
    model = PERDQN("EmbeddingMlpPolicy", env, seed=0, policy_kwargs={"net_arch": [24, 12]})
    model.save(tmp_path / "model.zip")
    loaded = PERDQN.load(tmp_path / "model.zip", env=env)
    assert loaded.q_net.features_extractor.features_dim == 24
    assert [layer.out_features for layer in loaded.q_net.q_net if isinstance(layer, th.nn.Linear)] == [12, 4]
    cells = th.arange(100)[:, None]
    with th.no_grad():
        np.testing.assert_array_equal(model.q_net(cells).numpy(), loaded.q_net(cells).numpy())
    observation, _ = env.reset(seed=0)
    assert loaded.predict(observation, deterministic=True)[0] == model.predict(observation, deterministic=True)[0]


def test_bad_settings_say_what_to_change(paper3):
    onehot = scenario_env(paper3, "single", 0, observation="onehot")
    with pytest.raises(ValueError, match="observation='cell'.*use policy='MlpPolicy'"):
        PERDQN("EmbeddingMlpPolicy", onehot)
    cell = scenario_env(paper3, "single", 0, observation="cell")
    with pytest.raises(ValueError, match="at least one layer"):
        PERDQN("EmbeddingMlpPolicy", cell, policy_kwargs={"net_arch": []})
    with pytest.raises(ValueError, match="from net_arch"):
        PERDQN("EmbeddingMlpPolicy", cell, policy_kwargs={"features_extractor_kwargs": {"embedding_dim": 8}})
