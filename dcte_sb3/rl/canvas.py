"""A convolutional features extractor for the ``canvas`` observation (a stage-3 window on a
fixed canvas, :class:`~dcte_sb3.envs.observations.CanvasEncoder`): the same weights read every
cell alike, so that what the network learns of a pass in one corner of one window holds in any
other, where an MLP on the flat canvas must learn it cell by cell.

Use it as SB3 takes any extractor::

    PERDQN("MlpPolicy", env, policy_kwargs={"features_extractor_class": CanvasCNN,
                                           "features_extractor_kwargs": {"size": 11}})
"""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

#: values after the canvas's channels: the two clocks
CLOCKS = 2


class CanvasCNN(BaseFeaturesExtractor):
    """Three 3 x 3 convolutions over the canvas's channels, flattened, beside the two clocks.

    :param size: the canvas's side (the env's ``observation_kwargs['size']``).
    :param channels: output channels of each convolution.
    """

    def __init__(self, observation_space: spaces.Box, size: int = 11, channels: tuple[int, ...] = (32, 64, 64)):
        cells = size * size
        planes, rest = divmod(int(observation_space.shape[0]) - CLOCKS, cells)
        if rest or planes < 1:
            raise ValueError(
                f"CanvasCNN needs a canvas observation of {size} x {size} cells, got shape {observation_space.shape}"
            )
        layers: list[nn.Module] = []
        previous = planes
        for width in channels:
            layers += [nn.Conv2d(previous, width, kernel_size=3, padding=1), nn.ReLU()]
            previous = width
        super().__init__(observation_space, features_dim=previous * cells + CLOCKS)
        self.size, self.planes = size, planes
        self.convolutions = nn.Sequential(*layers, nn.Flatten())

    def forward(self, observations: th.Tensor) -> th.Tensor:
        canvas = observations[:, :-CLOCKS].reshape(-1, self.planes, self.size, self.size)
        return th.cat([self.convolutions(canvas), observations[:, -CLOCKS:]], dim=1)
