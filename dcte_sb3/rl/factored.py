"""A factored joint Q-network for stage 3: per-robot utilities plus pairwise terms, summed into
the ``Discrete(5 ** k)`` joint action values SB3's DQN expects (``policy="FactoredMlpPolicy"``).

``Q(s, a) = sum_i U(x_i, a_i) + sum_{i<j} P(x_i, x_j, a_i, a_j)``, where ``x_i`` is robot i's part
of the joint observation (its encoder features and the shared trailing features, such as the
clock) and ``a_i`` is base-5 digit i of the joint action (the paper's Algorithm 1). ``U`` and
``P`` are two small MLPs shared by all robots and all pairs, so what one robot learns about
moving to its goal serves the others, and the network grows with the pairs rather than with
``5 ** k``. Greedy action selection is the argmax over the summed joint values, as in
:class:`stable_baselines3.dqn.policies.QNetwork`.
"""

from __future__ import annotations

import itertools
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, create_mlp
from stable_baselines3.dqn.policies import DQNPolicy
from torch import nn

N_ROBOT_ACTIONS = 5


def robots_of(action_space: spaces.Discrete) -> int:
    """k for a ``Discrete(5 ** k)`` joint action space."""
    n, k = int(action_space.n), 0
    while N_ROBOT_ACTIONS**k < n:
        k += 1
    if N_ROBOT_ACTIONS**k != n:
        raise ValueError(f"a factored Q-network needs Discrete(5 ** k) joint actions, got {action_space}")
    return k


class FactoredQNetwork(BasePolicy):
    """Joint action values as a sum of per-robot and pairwise terms; see the module docstring.

    :param shared_features: how many trailing features of the observation every robot sees (the
        clock of ``time_feature``); ``None`` infers it as the observation size modulo k.
    """

    action_space: spaces.Discrete

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        shared_features: int | None = None,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.net_arch = [64] if net_arch is None else list(net_arch)
        self.activation_fn = activation_fn
        self.features_dim = features_dim
        self.n_robots = robots_of(action_space)
        k = self.n_robots
        self.shared_features = features_dim % k if shared_features is None else int(shared_features)
        per_robot, remainder = divmod(features_dim - self.shared_features, k)
        if remainder or per_robot < 1:
            raise ValueError(
                f"{features_dim} features do not split into {k} robots and {self.shared_features} shared ones"
            )
        self.per_robot = per_robot
        shared = self.shared_features
        self.utility = nn.Sequential(*create_mlp(per_robot + shared, N_ROBOT_ACTIONS, self.net_arch, activation_fn))
        self.pairwise = nn.Sequential(
            *create_mlp(2 * per_robot + shared, N_ROBOT_ACTIONS**2, self.net_arch, activation_fn)
        )
        joint = th.arange(N_ROBOT_ACTIONS**k)
        digits = th.stack([(joint // N_ROBOT_ACTIONS**i) % N_ROBOT_ACTIONS for i in range(k)], dim=1)
        self.pairs = list(itertools.combinations(range(k), 2))
        self.register_buffer("digits", digits, persistent=False)
        pair_index = [digits[:, i] * N_ROBOT_ACTIONS + digits[:, j] for i, j in self.pairs]
        self.register_buffer(
            "pair_index",
            th.stack(pair_index) if pair_index else th.zeros((0, len(joint)), dtype=th.long),
            persistent=False,
        )

    def forward(self, obs: th.Tensor) -> th.Tensor:
        features = self.extract_features(obs, self.features_extractor)
        k, f, s = self.n_robots, self.per_robot, self.shared_features
        robots = features[:, : k * f].reshape(len(features), k, f)
        shared = features[:, k * f :]
        inputs = th.cat([robots, shared[:, None, :].expand(-1, k, s)], dim=2)
        utilities = self.utility(inputs)  # (batch, k, 5)
        q_values = sum(utilities[:, i, self.digits[:, i]] for i in range(k))
        if self.pairs:
            left = th.stack([robots[:, i] for i, _ in self.pairs], dim=1)
            right = th.stack([robots[:, j] for _, j in self.pairs], dim=1)
            pair_inputs = th.cat([left, right, shared[:, None, :].expand(-1, len(self.pairs), s)], dim=2)
            pairwise = self.pairwise(pair_inputs)  # (batch, pairs, 25)
            q_values = q_values + sum(pairwise[:, p, self.pair_index[p]] for p in range(len(self.pairs)))
        return q_values

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return self(observation).argmax(dim=1).reshape(-1)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch,
            features_dim=self.features_dim,
            activation_fn=self.activation_fn,
            features_extractor=self.features_extractor,
            shared_features=self.shared_features,
        )
        return data


class FactoredDQNPolicy(DQNPolicy):
    """:class:`~stable_baselines3.dqn.policies.DQNPolicy` with :class:`FactoredQNetwork` as its
    online and target networks; ``policy_kwargs`` take ``shared_features`` beside DQN's own."""

    def __init__(self, *args: Any, shared_features: int | None = None, **kwargs: Any) -> None:
        self.shared_features = shared_features
        super().__init__(*args, **kwargs)

    def make_q_net(self) -> FactoredQNetwork:
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        return FactoredQNetwork(**net_args, shared_features=self.shared_features).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "shared_features": self.shared_features}
