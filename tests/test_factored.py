"""The factored joint Q-network: its values are the sum of its terms, in the codec's digit order."""

import itertools

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from dcte_sb3 import PERDQN
from dcte_sb3.envs import decode_joint_action, scenario_env
from dcte_sb3.rl.factored import FactoredQNetwork
from dcte_sb3.world import load_scenario


@pytest.fixture
def three_robot_model():
    env = scenario_env(load_scenario("paper3"), "joint", observation="window", time_feature=True)
    return env, PERDQN("FactoredMlpPolicy", env, policy_kwargs={"net_arch": [16]}, learning_starts=10, seed=0)


def test_joint_values_are_utilities_plus_pairwise_terms_by_robot_digit(three_robot_model):
    env, model = three_robot_model
    net = model.q_net
    assert (net.n_robots, net.shared_features) == (3, 1)
    observation, _ = env.reset(seed=0)
    x = th.as_tensor(observation[None])
    f, clock = net.per_robot, x[:, -1:]
    robot = [x[:, i * f : (i + 1) * f] for i in range(3)]
    with th.no_grad():
        joint = net(x)[0]
        utilities = [net.utility(th.cat([robot[i], clock], dim=1))[0] for i in range(3)]
        pairwise = {
            (i, j): net.pairwise(th.cat([robot[i], robot[j], clock], dim=1))[0].reshape(5, 5)
            for i, j in itertools.combinations(range(3), 2)
        }
    for action in (0, 7, 31, 124):
        moves = decode_joint_action(action, 3)
        expected = sum(utilities[i][moves[i]] for i in range(3))
        expected += sum(term[moves[i], moves[j]] for (i, j), term in pairwise.items())
        assert float(joint[action]) == pytest.approx(float(expected), abs=1e-5)


def test_a_factored_model_learns_saves_and_loads(three_robot_model, tmp_path):
    env, model = three_robot_model
    model.learn(200)
    model.save(tmp_path / "factored.zip")
    loaded = PERDQN.load(tmp_path / "factored.zip", env=env)
    assert isinstance(loaded.q_net, FactoredQNetwork) and isinstance(loaded.q_net_target, FactoredQNetwork)
    observation, _ = env.reset(seed=1)
    assert np.array_equal(
        model.predict(observation, deterministic=True)[0], loaded.predict(observation, deterministic=True)[0]
    )


def test_bad_shapes_are_refused():
    box = spaces.Box(0, 1, (7,))
    with pytest.raises(ValueError, match="needs Discrete\\(5 \\*\\* k\\) joint actions, got Discrete\\(4\\)"):
        PERDQN("FactoredMlpPolicy", scenario_env(load_scenario("paper3"), "single", 0))  # Discrete(4)
    with pytest.raises(ValueError, match="7 features do not split into 2 robots and 0 shared ones"):
        FactoredQNetwork(box, spaces.Discrete(25), th.nn.Flatten(), 7, shared_features=0)
