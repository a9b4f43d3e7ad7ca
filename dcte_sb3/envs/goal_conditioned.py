"""One robot with a new start and goal at every reset: a map's goal-conditioned navigation task.

===================  =========================================================================
action space         ``Discrete(4)``: 0 up, 1 down, 2 left, 3 right (as ``SingleRobotGridEnv``)
observation space    ``observation="local"`` (default): ``Dict`` of ``cell``, the robot's cell
                     index (``Discrete``, one-hot encoded by SB3), ``goal_offset``, the goal
                     minus the position over the map's size (``Box(2)``), and ``walls``, the
                     obstacles and map edge in a (2r+1)^2 window around the robot
                     (``MultiBinary``); ``observation="cells"``: ``MultiDiscrete([cells,
                     cells])``, the robot's and the goal's cell index, both one-hot encoded
                     by SB3. On room-32-32-4 after 300,000 steps the local form's greedy policy
                     reached 65 of 100 random goals, the two one-hot cells 7 of 100 after 150,000
                     (benchmarks/notes/2026-12-24-experiment-log.md). :class:`HindsightGoalGridEnv` has the form SB3's
                     ``HerReplayBuffer`` needs
task                 at each reset a start and a goal, distinct and drawn uniformly from the
                     map's largest connected free area with the env's own random generator, or
                     given as ``reset(options={"start": cell, "goal": cell})``
rewards, dynamics    those of :class:`~dcte_sb3.envs.SingleRobotGridEnv` (the paper's, with the
                     same shaping and reward options) for the episode's start and goal
termination          at the goal, or at a collision when ``terminate_on_collision``
truncation           after ``max_episode_steps``, by default 2 x the episode's shortest distance + 10
===================  =========================================================================

One policy trained here serves every robot on the map: its greedy rollout from a robot's start
with the robot's goal is that robot's path (stage 1's ``learn_shared_policy_paths``).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np
from gymnasium import spaces

from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.world.grid import UNREACHABLE, Cell, as_grid, distance_map
from dcte_sb3.world.random_grid import largest_free_area

#: Distance maps kept for recent goals (int32, so 16 KB each on a 64 x 64 map).
DISTANCE_CACHE_SIZE = 1024


class GoalConditionedGridEnv(GridWorldEnv):
    """See the module docstring. Options are :class:`SingleRobotGridEnv`'s but for the
    observation (``local`` or ``cells``, with ``window_radius`` for ``local``), reservations
    and ``start_time``."""

    def __init__(
        self,
        grid: object,
        observation: str = "local",
        window_radius: int = 2,
        max_episode_steps: int | None = None,
        **options: Any,
    ) -> None:
        array = as_grid(grid)
        if observation not in ("local", "cells"):
            raise ValueError(f"observation must be 'local' or 'cells', got {observation!r}")
        if window_radius < 1:
            raise ValueError(f"window_radius must be at least 1, got {window_radius}")
        self.task_cells = np.argwhere(largest_free_area(array))
        if len(self.task_cells) < 2:
            raise ValueError("the map needs two connected free cells for a goal-conditioned task")
        for key in ("observation_kwargs", "time_feature", "reservations", "start_time"):
            if key in options:
                raise ValueError(f"GoalConditionedGridEnv takes no {key} option")
        first, last = (tuple(map(int, cell)) for cell in self.task_cells[[0, -1]])
        super().__init__(array, [first], [last], observation="relative", max_episode_steps=max_episode_steps, **options)
        self.action_space = spaces.Discrete(4)
        self.observation_form = observation
        self.window_radius = window_radius
        self._padded_walls = np.pad(array, window_radius, constant_values=True).astype(np.int8)
        self._scale = np.array([max(array.shape[0] - 1, 1), max(array.shape[1] - 1, 1)], dtype=np.float32)
        if observation == "cells":
            self.observation_space = spaces.MultiDiscrete([array.size, array.size])
        else:
            side = 2 * window_radius + 1
            self.observation_space = spaces.Dict(
                {
                    "cell": spaces.Discrete(array.size),
                    "goal_offset": spaces.Box(-1.0, 1.0, (2,), np.float32),
                    "walls": spaces.MultiBinary(side * side),
                }
            )
        self._fixed_episode_steps = max_episode_steps
        self._goal_distances: OrderedDict[Cell, np.ndarray] = OrderedDict()

    def robot_moves(self, action: int) -> np.ndarray:
        return np.array([action], dtype=np.int64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        # Seed first: the task is drawn with the env's own generator.
        super(GridWorldEnv, self).reset(seed=seed)
        options = options or {}
        if "start" in options or "goal" in options:
            start, goal = self._given_task(options)
        else:
            picks = self.np_random.choice(len(self.task_cells), size=2, replace=False)
            start, goal = (tuple(map(int, self.task_cells[i])) for i in picks)
        distances = self._distances_to(goal)
        if distances[start] == UNREACHABLE:
            raise ValueError(f"goal {list(goal)} is unreachable from start {list(start)}")
        self.starts = np.array([start], dtype=np.int64)
        self.goals = np.array([goal], dtype=np.int64)
        self._distances = distances[None].astype(np.int64)
        if self._fixed_episode_steps is None:
            self.max_episode_steps = 2 * int(distances[start]) + 10
        return super().reset(seed=None)

    def _given_task(self, options: dict[str, Any]) -> tuple[Cell, Cell]:
        cells = []
        for role in ("start", "goal"):
            if role not in options:
                raise ValueError("reset options need both 'start' and 'goal'")
            cell = (int(options[role][0]), int(options[role][1]))
            if not (0 <= cell[0] < self.grid.shape[0] and 0 <= cell[1] < self.grid.shape[1]) or self.grid[cell]:
                raise ValueError(f"{role} {list(cell)} is not a free cell of the map")
            cells.append(cell)
        return cells[0], cells[1]

    def _distances_to(self, goal: Cell) -> np.ndarray:
        cached = self._goal_distances.get(goal)
        if cached is None:
            cached = distance_map(self.grid, goal).astype(np.int32)
            self._goal_distances[goal] = cached
            if len(self._goal_distances) > DISTANCE_CACHE_SIZE:
                self._goal_distances.popitem(last=False)
        else:
            self._goal_distances.move_to_end(goal)
        return cached

    def _observation(self) -> np.ndarray | dict[str, np.ndarray]:
        cols = self.grid.shape[1]
        position, goal = self._positions[0], self.goals[0]
        if self.observation_form == "cells":
            return np.array([position[0] * cols + position[1], goal[0] * cols + goal[1]], dtype=np.int64)
        return {
            "cell": np.int64(position[0] * cols + position[1]),
            "goal_offset": ((goal - position) / self._scale).astype(np.float32),
            "walls": self._walls_around(position),
        }

    def _walls_around(self, position: np.ndarray) -> np.ndarray:
        """The obstacles and map edge in the (2r+1)^2 window around ``position``, flattened."""
        side = 2 * self.window_radius + 1
        return self._padded_walls[position[0] : position[0] + side, position[1] : position[1] + side].ravel().copy()


class HindsightGoalGridEnv(GoalConditionedGridEnv):
    """:class:`GoalConditionedGridEnv` in the form of Gymnasium-Robotics' goal-conditioned envs,
    for SB3's ``HerReplayBuffer``: a ``Dict`` of ``observation`` (the walls window),
    ``achieved_goal`` and ``desired_goal`` (the robot's and the goal's (row, col) over the map's
    size, ``Box(2)`` each), with :meth:`compute_reward` for relabelled goals.

    The reward is :meth:`compute_reward`'s: the goal reward where the achieved goal is the desired
    one, else the move's own paper reward (collision, return to start, free move), which
    ``info["move_reward"]`` keeps for relabelling. There is no reward shaping: a relabelled goal
    has no distance map.
    """

    def __init__(self, grid: object, window_radius: int = 2, max_episode_steps: int | None = None, **options: Any):
        if options.get("reward_shaping"):
            raise ValueError("HindsightGoalGridEnv takes no reward_shaping: relabelled goals have no distance map")
        if "observation" in options:
            raise ValueError("HindsightGoalGridEnv has one observation form, the goal env's; it takes no observation")
        super().__init__(grid, window_radius=window_radius, max_episode_steps=max_episode_steps, **options)
        self.observation_form = "goal"
        side = 2 * window_radius + 1
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.MultiBinary(side * side),
                "achieved_goal": spaces.Box(0.0, 1.0, (2,), np.float32),
                "desired_goal": spaces.Box(0.0, 1.0, (2,), np.float32),
            }
        )

    def step(self, action: int | np.integer) -> tuple[Any, float, bool, bool, dict]:
        observation, reward, terminated, truncated, info = super().step(action)
        # Without shaping the step's reward is the paper's: the goal reward on arrival (which ends
        # the episode), else the move's own, which relabelling keeps.
        info["move_reward"] = self.move_reward if self._at_goal[0] else reward
        reward = float(self.compute_reward(observation["achieved_goal"], observation["desired_goal"], info))
        return observation, reward, terminated, truncated, info

    def _observation(self) -> dict[str, np.ndarray]:
        position, goal = self._positions[0], self.goals[0]
        return {
            "observation": self._walls_around(position),
            "achieved_goal": (position / self._scale).astype(np.float32),
            "desired_goal": (goal / self._scale).astype(np.float32),
        }

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Rewards for the ``goal`` form, vectorised as SB3's ``HerReplayBuffer`` calls it:
        ``achieved_goal`` and ``desired_goal`` of shape ``(..., 2)``, ``info`` one dict or an
        array of them, one for all or one per goal (a missing ``move_reward`` counts as a free
        move: SB3 passes empty dicts unless ``copy_info_dict=True``)."""
        achieved, desired = np.asarray(achieved_goal, dtype=np.float64), np.asarray(desired_goal, dtype=np.float64)
        # positions are multiples of 1 / scale: half a cell apart tells the same cell
        reached = (np.abs(achieved - desired) * self._scale < 0.5).all(axis=-1)
        infos = [info] if isinstance(info, dict) else list(np.asarray(info, dtype=object).ravel())
        moves = np.array([i.get("move_reward", self.move_reward) if i else self.move_reward for i in infos])
        if moves.size == 1:
            moves = np.full(reached.shape, moves[0])
        elif moves.size == reached.size:
            moves = moves.reshape(reached.shape)
        else:
            raise ValueError(f"compute_reward got {moves.size} info dicts for {reached.size} goals")
        return np.where(reached, self.goal_reward, moves).astype(np.float32)
