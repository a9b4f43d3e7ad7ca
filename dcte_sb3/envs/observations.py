"""Observation encoders of the grid envs: pick one by name with the env's ``observation`` option.

=============  ==============================================================================
name           features per robot (stacked over robots, robot 1 first)
=============  ==============================================================================
``relative``   paper-like: (goal - position) / (rows - 1, cols - 1), two values in [-1, 1]
``onehot``     a one-hot vector of the robot's cell, rows * cols values
``cell``       the robot's cell index ``row * cols + col``: ``Discrete(rows * cols)`` for one
               robot, ``MultiDiscrete`` for several. SB3 one-hot encodes such observations
               before the network, so the network sees exactly ``onehot``'s input, while a
               replay buffer stores one integer per robot instead of rows * cols floats (on a
               64 x 64 map, 8 bytes instead of 16 KB per observation)
``window``     a (2r+1)^2 egocentric window in three channels (obstacles and the map edge, other
               robots, cells reserved at the next step) followed by the ``relative`` pair
``canvas``     the whole map on a fixed ``size`` x ``size`` canvas (centred; cells off the map
               blocked), for every map up to that size alike: obstacles, cells reserved now and
               at the next two steps, then each robot's cell and each robot's goal, one
               channel each; then the steps elapsed and left over ``horizon``. A joint policy
               pretrained on many stage-3 windows reads any window this way
=============  ==============================================================================

With ``time_feature=True`` every encoder but ``cell`` and ``canvas`` (which has its own clock)
appends one value, the elapsed fraction of the episode's step limit: space-time reservations make
the right move depend on the clock.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from dcte_sb3.envs.reservations import SpaceTimeReservations


@dataclass(frozen=True, eq=False)
class GridLayout:
    """What an encoder may see of an env: fixed at construction."""

    blocked: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    reservations: SpaceTimeReservations | None
    start_time: int
    max_episode_steps: int

    @property
    def n_robots(self) -> int:
        return len(self.goals)


class ObservationEncoder(ABC):
    """Turns robot positions ``(n_robots, 2)`` and the absolute step ``t`` into an observation:
    a float32 vector (``cell``: cell indices)."""

    def __init__(self, layout: GridLayout, time_feature: bool = False) -> None:
        self.layout = layout
        self.time_feature = time_feature
        size = self.features_per_robot() * layout.n_robots + int(time_feature)
        low, high = self.bounds()
        self.observation_space = spaces.Box(low=low, high=high, shape=(size,), dtype=np.float32)

    @abstractmethod
    def features_per_robot(self) -> int: ...

    @abstractmethod
    def bounds(self) -> tuple[float, float]: ...

    @abstractmethod
    def robot_features(self, positions: np.ndarray, t: int) -> np.ndarray:
        """Features of every robot, shape ``(n_robots, features_per_robot())``."""

    def encode(self, positions: np.ndarray, t: int) -> np.ndarray:
        features = self.robot_features(positions, t).astype(np.float32, copy=False).ravel()
        if self.time_feature:
            features = np.concatenate([features, [self._clock(t)]])
        return features

    def encode_batch(self, positions: np.ndarray, t: np.ndarray) -> np.ndarray:
        """:meth:`encode` of each episode of a batch: positions ``(episodes, robots, 2)`` and
        steps ``(episodes,)``, one observation per row."""
        return np.stack([self.encode(cells, int(step)) for cells, step in zip(positions, t, strict=True)])

    def _clocks(self, t: np.ndarray) -> np.ndarray:
        """:meth:`_clock` of each step of ``t``."""
        return np.minimum((t - self.layout.start_time) / self.layout.max_episode_steps, 1.0).astype(np.float32)

    def robot_observation_space(self) -> spaces.Space:
        """The space of one robot's part of the observation (:meth:`encode_per_robot`)."""
        low, high = self.bounds()
        size = self.features_per_robot() + int(self.time_feature)
        return spaces.Box(low=low, high=high, shape=(size,), dtype=np.float32)

    def encode_per_robot(self, positions: np.ndarray, t: int) -> np.ndarray:
        """One observation per robot, shape ``(n_robots, ...)``: its features, and the clock if on."""
        features = self.robot_features(positions, t).astype(np.float32, copy=False)
        if self.time_feature:
            features = np.concatenate([features, np.full((len(features), 1), self._clock(t))], axis=1)
        return features

    def _clock(self, t: int) -> np.float32:
        return np.float32(min((t - self.layout.start_time) / self.layout.max_episode_steps, 1.0))


class RelativeGoalEncoder(ObservationEncoder):
    """Position relative to the goal, normalised by the grid size (the paper's kind of input)."""

    def __init__(self, layout: GridLayout, time_feature: bool = False) -> None:
        rows, cols = layout.blocked.shape
        self._scale = np.array([max(rows - 1, 1), max(cols - 1, 1)], dtype=np.float32)
        super().__init__(layout, time_feature)

    def features_per_robot(self) -> int:
        return 2

    def bounds(self) -> tuple[float, float]:
        return -1.0, 1.0

    def robot_features(self, positions: np.ndarray, t: int) -> np.ndarray:
        return (self.layout.goals - positions) / self._scale


class OneHotPositionEncoder(ObservationEncoder):
    """One-hot cell index per robot: a tabular state inside a network."""

    def features_per_robot(self) -> int:
        return int(self.layout.blocked.size)

    def bounds(self) -> tuple[float, float]:
        return 0.0, 1.0

    def robot_features(self, positions: np.ndarray, t: int) -> np.ndarray:
        n = len(positions)
        features = np.zeros((n, self.layout.blocked.size), dtype=np.float32)
        features[np.arange(n), positions[:, 0] * self.layout.blocked.shape[1] + positions[:, 1]] = 1.0
        return features


class CellIndexEncoder(ObservationEncoder):
    """Each robot's cell index: the compact form of :class:`OneHotPositionEncoder` (see the table)."""

    def __init__(self, layout: GridLayout, time_feature: bool = False) -> None:
        if time_feature:
            raise ValueError("the cell observation is a cell index and has no time feature; use onehot")
        self.layout = layout
        self.time_feature = False
        cells = int(layout.blocked.size)
        if layout.n_robots == 1:
            self.observation_space = spaces.Discrete(cells)
        else:
            self.observation_space = spaces.MultiDiscrete(np.full(layout.n_robots, cells))

    def features_per_robot(self) -> int:
        return 1

    def bounds(self) -> tuple[float, float]:
        return 0.0, float(self.layout.blocked.size - 1)

    def robot_features(self, positions: np.ndarray, t: int) -> np.ndarray:
        return positions[:, :1] * self.layout.blocked.shape[1] + positions[:, 1:]

    def encode(self, positions: np.ndarray, t: int) -> np.ndarray:
        index = positions[:, 0] * self.layout.blocked.shape[1] + positions[:, 1]
        return np.int64(index[0]) if self.layout.n_robots == 1 else index.astype(np.int64)

    def robot_observation_space(self) -> spaces.Space:
        return spaces.Discrete(int(self.layout.blocked.size))

    def encode_per_robot(self, positions: np.ndarray, t: int) -> np.ndarray:
        return (positions[:, 0] * self.layout.blocked.shape[1] + positions[:, 1]).astype(np.int64)

    def encode_batch(self, positions: np.ndarray, t: np.ndarray) -> np.ndarray:
        index = (positions[..., 0] * self.layout.blocked.shape[1] + positions[..., 1]).astype(np.int64)
        return index[:, 0] if self.layout.n_robots == 1 else index


class LocalWindowEncoder(ObservationEncoder):
    """What a robot's sensors would see around it, plus where its goal lies.

    :param radius: the window spans ``2 * radius + 1`` cells each way.
    """

    def __init__(self, layout: GridLayout, time_feature: bool = False, radius: int = 2) -> None:
        if radius < 1:
            raise ValueError(f"window radius must be at least 1, got {radius}")
        self.radius = radius
        self._relative = RelativeGoalEncoder(layout)
        self._walls = np.pad(layout.blocked, radius, constant_values=True)
        if layout.reservations is not None:
            held = layout.reservations.holder != -1
            self._reserved = np.pad(held, ((0, 0), (radius, radius), (radius, radius)), constant_values=False)
        else:
            self._reserved = None
        # Each window is one gather of flat indices into the padded grid: a robot's window
        # corner (its cell, in padded coordinates) plus the window's offsets, row by row.
        self._width = self._walls.shape[1]
        size = 2 * radius + 1
        self._offsets = (np.arange(size)[:, None] * self._width + np.arange(size)[None, :]).ravel()
        self._flat_walls = self._walls.ravel()
        self._flat_reserved = None if self._reserved is None else self._reserved.reshape(len(self._reserved), -1)
        self._centre = radius * size + radius
        super().__init__(layout, time_feature)

    def features_per_robot(self) -> int:
        return 3 * (2 * self.radius + 1) ** 2 + 2

    def bounds(self) -> tuple[float, float]:
        return -1.0, 1.0

    def robot_features(self, positions: np.ndarray, t: int) -> np.ndarray:
        return self._batch_features(positions[None], np.array([t]))[0]

    def encode_batch(self, positions: np.ndarray, t: np.ndarray) -> np.ndarray:
        features = self._batch_features(positions, t).reshape(len(positions), -1)
        if self.time_feature:
            features = np.concatenate([features, self._clocks(t)[:, None]], axis=1)
        return features

    def _batch_features(self, positions: np.ndarray, t: np.ndarray) -> np.ndarray:
        """:meth:`robot_features` of each episode: ``(episodes, robots, features)``."""
        cells = self._offsets.size
        # window cell k of robot i; robot i's own cell (padded) is its window's centre
        window = (positions[..., 0] * self._width + positions[..., 1])[..., None] + self._offsets
        robots = window[..., self._centre]
        others = (window[..., :, None] == robots[:, None, None, :]).any(axis=3)
        others[..., self._centre] = False
        features = np.empty((*positions.shape[:2], self.features_per_robot()), dtype=np.float32)
        features[..., :cells] = self._flat_walls[window]
        features[..., cells : 2 * cells] = others
        if self._flat_reserved is not None:
            layer = np.minimum(t + 1, len(self._flat_reserved) - 1)
            features[..., 2 * cells : 3 * cells] = self._flat_reserved[layer[:, None, None], window]
        else:
            features[..., 2 * cells : 3 * cells] = 0.0
        features[..., -2:] = self._relative.robot_features(positions, t)
        return features


_NO_ROBOT_FORM = "the canvas observation is one for all robots; it has no per-robot form"


class CanvasEncoder(ObservationEncoder):
    """The whole map and every robot on one fixed canvas (see the module's table).

    :param size: the canvas's side: maps up to ``size`` x ``size`` cells.
    :param horizon: the steps the two clock values are counted in (clipped to 1).
    """

    #: channels beside the robots' own: obstacles, and cells reserved at t, t + 1 and t + 2
    SHARED_CHANNELS = 4

    def __init__(self, layout: GridLayout, time_feature: bool = False, size: int = 11, horizon: int = 32) -> None:
        if time_feature:
            raise ValueError("the canvas observation has its own clock; leave time_feature off")
        rows, cols = layout.blocked.shape
        if rows > size or cols > size:
            raise ValueError(f"the canvas observation holds maps up to {size} x {size} cells, got {rows} x {cols}")
        self.layout, self.time_feature, self.size, self.horizon = layout, False, int(size), int(horizon)
        self._offset = np.array([(size - rows) // 2, (size - cols) // 2])
        self._blocked = np.ones((size, size), dtype=np.float32)
        self._window = np.s_[self._offset[0] : self._offset[0] + rows, self._offset[1] : self._offset[1] + cols]
        self._blocked[self._window] = layout.blocked
        self._goals = np.zeros((layout.n_robots, size, size), dtype=np.float32)
        for robot, goal in enumerate(layout.goals + self._offset):
            self._goals[robot, goal[0], goal[1]] = 1.0
        self._reserved = None
        if layout.reservations is not None:
            held = layout.reservations.holder != -1
            self._reserved = np.zeros((len(held), size, size), dtype=np.float32)
            self._reserved[:, self._window[0], self._window[1]] = held
        channels = self.SHARED_CHANNELS + 2 * layout.n_robots
        self.observation_space = spaces.Box(0.0, 1.0, shape=(channels * size * size + 2,), dtype=np.float32)

    def features_per_robot(self) -> int:
        return 2 * self.size * self.size

    def bounds(self) -> tuple[float, float]:
        return 0.0, 1.0

    def robot_features(self, positions: np.ndarray, t: int) -> np.ndarray:
        raise ValueError(_NO_ROBOT_FORM)

    def robot_observation_space(self) -> spaces.Space:
        raise ValueError(_NO_ROBOT_FORM)

    def encode(self, positions: np.ndarray, t: int) -> np.ndarray:
        return self.encode_batch(positions[None], np.array([t]))[0]

    def encode_batch(self, positions: np.ndarray, t: np.ndarray) -> np.ndarray:
        episodes, robots = positions.shape[:2]
        canvas = np.zeros((episodes, self.SHARED_CHANNELS + 2 * robots, self.size, self.size), dtype=np.float32)
        canvas[:, 0] = self._blocked
        if self._reserved is not None:
            for ahead in range(3):
                canvas[:, 1 + ahead] = self._reserved[np.minimum(t + ahead, len(self._reserved) - 1)]
        placed = positions + self._offset
        episode = np.repeat(np.arange(episodes), robots)
        robot = np.tile(np.arange(robots), episodes)
        canvas[episode, self.SHARED_CHANNELS + robot, placed[..., 0].ravel(), placed[..., 1].ravel()] = 1.0
        canvas[:, self.SHARED_CHANNELS + robots :] = self._goals
        elapsed = (np.asarray(t) - self.layout.start_time).astype(np.float32)
        left = self.layout.max_episode_steps - elapsed
        clocks = np.clip(np.stack([elapsed, left], axis=1) / self.horizon, 0.0, 1.0)
        return np.concatenate([canvas.reshape(episodes, -1), clocks], axis=1)

    def encode_per_robot(self, positions: np.ndarray, t: int) -> np.ndarray:
        raise ValueError(_NO_ROBOT_FORM)


ENCODERS: dict[str, type[ObservationEncoder]] = {
    "relative": RelativeGoalEncoder,
    "onehot": OneHotPositionEncoder,
    "cell": CellIndexEncoder,
    "window": LocalWindowEncoder,
    "canvas": CanvasEncoder,
}


def make_encoder(name: str, layout: GridLayout, time_feature: bool = False, **kwargs: Any) -> ObservationEncoder:
    try:
        encoder_class = ENCODERS[name]
    except KeyError:
        raise ValueError(f"unknown observation {name!r}; choose one of {', '.join(ENCODERS)}") from None
    return encoder_class(layout, time_feature, **kwargs)
