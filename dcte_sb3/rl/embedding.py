"""A Q-network for cell-index observations whose first layer is an embedding lookup
(``policy="EmbeddingMlpPolicy"``).

SB3 turns a ``Discrete(n)`` observation into a one-hot vector of ``n`` floats and feeds it to a
``Linear(n, h)`` layer. On a 64 x 64 map that is a 4096-wide matrix product per sample, forward
and backward, to pick one column of the weights. :class:`CellEmbedding` picks the column
directly: ``weight[cell] + bias``, the same function with the same parameters, initialised as
that ``Linear`` layer is, so a policy with ``net_arch=[h, ...]`` computes what ``MlpPolicy``
with the same ``net_arch`` computes, at the cost of a gather. ``MultiDiscrete`` observations (one
cell per robot) sum one lookup per component, as a ``Linear`` layer does on their concatenated
one-hot vectors.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork
from torch import nn
from torch.nn import functional as F


def _index_sizes(observation_space: spaces.Space) -> list[int]:
    if isinstance(observation_space, spaces.Discrete):
        return [int(observation_space.n)]
    if isinstance(observation_space, spaces.MultiDiscrete) and observation_space.nvec.ndim == 1:
        return [int(n) for n in observation_space.nvec]
    raise ValueError(
        f"EmbeddingMlpPolicy needs Discrete or MultiDiscrete observations (cell indices: the grid envs' "
        f"observation='cell'), got {observation_space}; use policy='MlpPolicy' for other observations"
    )


class CellEmbedding(BaseFeaturesExtractor):
    """``activation(sum_i weight[offset_i + obs_i] + bias)`` for integer observations: the first
    layer of an MLP on one-hot inputs, without the one-hot vectors.

    :param embedding_dim: the layer's width, the features' size.
    """

    def __init__(
        self, observation_space: spaces.Space, embedding_dim: int = 64, activation_fn: type[nn.Module] = nn.ReLU
    ) -> None:
        sizes = _index_sizes(observation_space)
        super().__init__(observation_space, features_dim=embedding_dim)
        # drawn as SB3's first Linear layer would be, so both policies start from the same values
        linear = nn.Linear(sum(sizes), embedding_dim)
        self.weight = nn.Parameter(linear.weight.detach().t().contiguous())
        self.bias = nn.Parameter(linear.bias.detach().clone())
        self.register_buffer("offsets", th.as_tensor(np.cumsum([0, *sizes[:-1]]), dtype=th.long), persistent=False)
        self.activation = activation_fn()

    def forward(self, observations: th.Tensor) -> th.Tensor:
        cells = observations.long().reshape(len(observations), -1) + self.offsets
        return self.activation(F.embedding(cells, self.weight).sum(dim=1) + self.bias)


class EmbeddingQNetwork(QNetwork):
    """:class:`~stable_baselines3.dqn.policies.QNetwork` that hands the raw cell indices to its
    :class:`CellEmbedding` instead of SB3's one-hot preprocessing."""

    def extract_features(self, obs: th.Tensor, features_extractor: BaseFeaturesExtractor) -> th.Tensor:
        return features_extractor(obs)


class EmbeddingDQNPolicy(DQNPolicy):
    """:class:`~stable_baselines3.dqn.policies.DQNPolicy` for cell-index observations.

    ``net_arch`` means what it means for ``MlpPolicy``, the hidden layers' sizes: the first is the
    :class:`CellEmbedding`, the others an MLP over it. ``features_extractor_kwargs`` go to the
    embedding beside its size (``embedding_dim`` is ``net_arch[0]``).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        lr_schedule,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        features_extractor_class: type[BaseFeaturesExtractor] = CellEmbedding,
        features_extractor_kwargs: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        net_arch = [64, 64] if net_arch is None else list(net_arch)
        if not net_arch:
            raise ValueError("EmbeddingMlpPolicy needs net_arch with at least one layer: the embedding's size")
        self.embedding_kwargs = dict(features_extractor_kwargs or {})
        if "embedding_dim" in self.embedding_kwargs:
            raise ValueError("EmbeddingMlpPolicy takes the embedding's size from net_arch[0], not embedding_dim")
        extractor_kwargs = {"embedding_dim": net_arch[0], "activation_fn": activation_fn, **self.embedding_kwargs}
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=extractor_kwargs,
            **kwargs,
        )

    def make_q_net(self) -> EmbeddingQNetwork:
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        net_args["net_arch"] = self.net_arch[1:]
        return EmbeddingQNetwork(**net_args).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "features_extractor_kwargs": self.embedding_kwargs}
