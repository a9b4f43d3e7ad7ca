"""The greedy rollout behind early stopping and stage reports."""

import numpy as np
import pytest

from dcte_sb3 import PERDQN
from dcte_sb3.envs import scenario_env
from dcte_sb3.rl.callbacks import GreedyRollout, _greedy_policy, greedy_rollout


def rollout_by_predict(model, env) -> GreedyRollout:
    """The plain loop: one ``predict`` per step."""
    obs, info = env.reset(seed=0)
    positions = [[tuple(map(int, cell)) for cell in info["positions"]]]
    collided = False
    while True:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(int(action))
        positions.append([tuple(map(int, cell)) for cell in info["positions"]])
        collided |= bool(np.any(info["collided"]))
        if terminated or truncated:
            return GreedyRollout(positions, bool(info["is_success"]), collided)


@pytest.mark.parametrize("policy", ["MlpPolicy", "EmbeddingMlpPolicy"])
@pytest.mark.parametrize("robot", [0, 1, 2])
def test_the_table_of_greedy_actions_gives_the_rollout_of_one_predict_per_step(paper3, policy, robot):
    env = scenario_env(paper3, "single", robot, observation="cell")
    model = PERDQN(policy, env, seed=robot, learning_starts=50, policy_kwargs={"net_arch": [16]})
    assert greedy_rollout(model, env) == rollout_by_predict(model, env)
    model.learn(1500)
    assert greedy_rollout(model, env) == rollout_by_predict(model, env)
    # every cell's action, not only those of the path
    act = _greedy_policy(model, env.observation_space)
    cells = range(env.observation_space.n)
    assert [act(cell) for cell in cells] == [int(model.predict(cell, deterministic=True)[0]) for cell in cells]


def test_a_vector_observation_is_rolled_out_with_predict(paper3):
    env = scenario_env(paper3, "single", 0, observation="onehot")
    model = PERDQN("MlpPolicy", env, seed=0, policy_kwargs={"net_arch": [16]})
    assert greedy_rollout(model, env) == rollout_by_predict(model, env)
