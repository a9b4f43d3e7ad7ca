"""The grid world both environments step: moves, collisions, rewards, shaping, reservations.

Each step is a handful of numpy operations over the robots: no per-cell Python loops.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from dcte_sb3.envs.grid_inputs import check_options, check_robots, goals_held_from, per_robot_rewards, static_mask
from dcte_sb3.envs.observations import GridLayout, ObservationEncoder, make_encoder
from dcte_sb3.envs.rendering import render_image, render_text
from dcte_sb3.envs.reservations import FREE, SpaceTimeReservations
from dcte_sb3.world.grid import MOVES, UNREACHABLE, Cell, as_grid, distance_map

#: The paper's rewards.
GOAL_REWARD = 1.0
MOVE_REWARD = 0.0
COLLISION_REWARD = -1.0
RETURN_TO_START_REWARD = -1.0


@dataclass(frozen=True, eq=False)
class GridStep:
    """What one step did to a batch of episodes (:meth:`GridWorldEnv.advance`): per episode and
    robot the new cells ``(episodes, robots, 2)``, the paper's rewards (no shaping), collisions
    and who is on its goal; per episode whether it terminated or was truncated."""

    positions: np.ndarray
    rewards: np.ndarray
    collided: np.ndarray
    at_goal: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


class GridWorldEnv(gym.Env[np.ndarray, np.int64]):
    """Shared core of :class:`SingleRobotGridEnv` and :class:`JointActionGridEnv`.

    Subclasses only say how an action number becomes one move per robot (:meth:`robot_moves`).
    The options are documented on the subclasses.
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        grid: object,
        starts: Sequence[Cell],
        goals: Sequence[Cell],
        *,
        observation: str = "onehot",
        observation_kwargs: dict[str, Any] | None = None,
        time_feature: bool = False,
        max_episode_steps: int | None = None,
        terminate_on_collision: bool = True,
        terminate_on_hit: bool = False,
        park_at_goal: bool = True,
        reward_shaping: bool = False,
        shaping_gamma: float = 1.0,
        goal_reward: float = GOAL_REWARD,
        move_reward: float = MOVE_REWARD,
        collision_reward: float = COLLISION_REWARD,
        return_to_start_reward: float = RETURN_TO_START_REWARD,
        leave_goal_rewards: Sequence[float] | None = None,
        static_reserved: object | None = None,
        reservations: SpaceTimeReservations | None = None,
        start_time: int = 0,
        final_goals: Sequence[bool] | None = None,
        goals_held_to: Sequence[int] | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        self.grid = as_grid(grid)
        self.blocked = self.grid | static_mask(self.grid, static_reserved)
        self.starts = np.array(starts, dtype=np.int64).reshape(-1, 2)
        self.goals = np.array(goals, dtype=np.int64).reshape(-1, 2)
        self.n_robots = len(self.starts)
        check_robots(self.grid, self.blocked, self.starts, self.goals)
        check_options(self.grid, reservations, start_time, render_mode, self.metadata["render_modes"], shaping_gamma)
        start_distances = self._start_distances()
        self.goal_from = self._goal_from(final_goals, reservations, start_time)
        self.goal_from = goals_held_from(self.goal_from, self.goals, goals_held_to, reservations)
        self.max_episode_steps = self._episode_limit(max_episode_steps, start_distances, start_time)
        self.terminate_on_collision = terminate_on_collision
        self.terminate_on_hit = terminate_on_hit
        self.park_at_goal = park_at_goal
        self.reward_shaping = reward_shaping
        self.shaping_gamma = shaping_gamma
        self.goal_reward = goal_reward
        self.move_reward = move_reward
        self.collision_reward = collision_reward
        self.return_to_start_reward = return_to_start_reward
        self.leave_goal_rewards = per_robot_rewards(leave_goal_rewards, self.n_robots)
        self.reservations = reservations
        self.start_time = int(start_time)
        self.render_mode = render_mode
        self.layout = GridLayout(
            blocked=self.blocked,
            starts=self.starts,
            goals=self.goals,
            reservations=reservations,
            start_time=self.start_time,
            max_episode_steps=self.max_episode_steps,
        )
        self.encoder: ObservationEncoder = make_encoder(
            observation, self.layout, time_feature, **(observation_kwargs or {})
        )
        self.observation_space = self.encoder.observation_space
        self._index_cells()
        self._positions = self.starts.copy()
        self._previous_positions = self._positions
        self._current_potential = self._potential(self._positions)
        self._at_goal = np.zeros(self.n_robots, dtype=bool)
        self._t = self.start_time
        self._elapsed = 0

    def _start_distances(self) -> np.ndarray:
        """Each robot's distance map to its goal (kept for shaping and search) and its start's
        distance there; an unreachable goal is bad input."""
        self._distances = np.stack([distance_map(self.blocked, tuple(goal)) for goal in self.goals])
        start_distances = self._distances[np.arange(self.n_robots), self.starts[:, 0], self.starts[:, 1]]
        for robot, distance in enumerate(start_distances, start=1):
            if distance == UNREACHABLE:
                raise ValueError(
                    f"robot {robot} goal {self.goals[robot - 1].tolist()} is unreachable "
                    f"from its start {self.starts[robot - 1].tolist()}"
                )
        return start_distances

    def _episode_limit(self, max_episode_steps: int | None, start_distances: np.ndarray, start_time: int) -> int:
        if max_episode_steps is None:
            # time to wait for the latest goal to be free for good, and then to reach it
            waits = int(self.goal_from.max()) - int(start_time)
            max_episode_steps = 2 * int(start_distances.max()) + 10 + max(0, waits)
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be positive, got {max_episode_steps}")
        return int(max_episode_steps)

    def _index_cells(self) -> None:
        # Obstacles and reserved cells with a one-cell border of wall: the map edge needs no test.
        self._walls = np.pad(self.blocked, 1, constant_values=True)
        # A step looks cells up by flat index: a few numpy calls per step on arrays of a few robots,
        # whose per-call cost, not the arithmetic, is most of a step's time.
        self._padded_width = self.grid.shape[1] + 2
        self._flat_walls = self._walls.ravel()
        self._robot_index = np.arange(self.n_robots)
        self._index_starts_and_goals()
        self._off_diagonal = ~np.eye(self.n_robots, dtype=bool)

    def _goal_from(
        self, final_goals: Sequence[bool] | None, reservations: SpaceTimeReservations | None, start_time: int
    ) -> np.ndarray:
        """Per robot, the first step (the env's clock) from which standing on its goal counts:
        ``start_time``, or for a robot of ``final_goals`` the step after the last at which a
        reservation holds its goal, since it stays there for good once the episode is over."""
        goal_from = np.full(self.n_robots, int(start_time), dtype=np.int64)
        if final_goals is None:
            return goal_from
        if len(final_goals) != self.n_robots:
            raise ValueError(f"final_goals must give one flag per robot ({self.n_robots}), got {list(final_goals)}")
        if reservations is None:
            return goal_from
        final = np.asarray(final_goals, dtype=bool)
        for robot in np.nonzero(final)[0]:
            row, col = self.goals[robot]
            if reservations.holder[-1, row, col] != FREE:
                raise ValueError(f"robot {robot + 1} goal {self.goals[robot].tolist()} is reserved for good")
        # a final goal is held to the reservations' last step; the others to none (-1)
        return goals_held_from(goal_from, self.goals, np.where(final, reservations.horizon - 1, -1), reservations)

    # --- the subclass hook --------------------------------------------------------------------
    def robot_moves(self, action: int) -> np.ndarray:
        """Move index (row of ``MOVES``) of every robot for ``action``."""
        raise NotImplementedError

    def robot_moves_batch(self, actions: np.ndarray) -> np.ndarray:
        """:meth:`robot_moves` of each of ``actions`` (already checked), shape ``(actions, robots)``."""
        return np.stack([self.robot_moves(int(action)) for action in actions])

    # --- Gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._index_starts_and_goals()  # a subclass may draw new ones for each episode
        self._positions = self.starts.copy()
        self._previous_positions = self._positions
        self._t = self.start_time
        self._elapsed = 0
        self._at_goal = (self._positions == self.goals).all(axis=1) & (self._t >= self.goal_from)
        self._current_potential = self._potential(self._positions)
        return self._observation(), self._info(np.zeros(self.n_robots, dtype=bool))

    def step(self, action: int | np.integer) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        action = int(action)
        if not 0 <= action < self.action_space.n:
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        rewards, collided, terminated, truncated = self.move_robots(self.robot_moves(action))
        reward = float(rewards.sum()) + self._shaping_reward()
        return self._observation(), reward, terminated, truncated, self._info(collided)

    def move_robots(self, moves: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool, bool]:
        """Advance one step with move ``moves[i]`` (a row of ``MOVES``) for robot i.

        Returns the paper's reward of each robot (no shaping), which robots collided, and whether
        the episode terminated or was truncated. :meth:`step` and the PettingZoo env share it.
        """
        step = self.advance(
            self._positions[None],
            np.asarray(moves)[None],
            self._at_goal[None],
            np.array([self._t]),
            np.array([self._elapsed]),
            self._flat_starts[None],
        )
        self._previous_positions = self._positions
        self._positions = step.positions[0]
        self._at_goal = step.at_goal[0]
        self._t += 1
        self._elapsed += 1
        return step.rewards[0], step.collided[0], bool(step.terminated[0]), bool(step.truncated[0])

    def advance(
        self,
        old: np.ndarray,
        moves: np.ndarray,
        at_goal: np.ndarray,
        t: np.ndarray,
        elapsed: np.ndarray,
        flat_starts: np.ndarray,
    ) -> GridStep:
        """One step of a batch of episodes of this env (:meth:`move_robots` is a batch of one).

        Episode b has the robots at ``old[b]`` (``(robots, 2)``), ``at_goal[b]`` on their goals,
        the clock at ``t[b]`` after ``elapsed[b]`` steps and its starts at ``flat_starts[b]``
        (flat cell indices; a reset may draw them). Nothing of this env changes: a batched
        vector env (:class:`~dcte_sb3.envs.GridBatchVecEnv`) steps all its copies in one call.
        """
        step = MOVES[moves]
        if self.park_at_goal:
            step = step * ~at_goal[..., None]
        new = old + step
        cols = self.grid.shape[1]
        old_cells = old[..., 0] * cols + old[..., 1]
        # the padded grid's flat index of (row, col) is that of (row + 1, col + 1)
        collided = self._flat_walls[(new[..., 0] + 1) * self._padded_width + new[..., 1] + 1]
        if collided.any():
            new[collided] = old[collided]
        new_cells = new[..., 0] * cols + new[..., 1]
        # Undoing one robot's move can block another that moved into its old cell, so repeat
        # until no moving robot clashes; every pass undoes at least one move.
        while True:
            clash = self._robot_clashes(old_cells, new_cells)
            if self.reservations is not None:
                clash |= self.reservations.conflicts(t[:, None], old_cells, new_cells)
            collided |= clash
            undo = clash & (new_cells != old_cells)
            if not undo.any():
                break
            new[undo] = old[undo]
            new_cells[undo] = old_cells[undo]

        # a final goal counts from the step after its last reservation (goal_from) on
        on_goal = (new_cells == self._flat_goals) & (t[:, None] + 1 >= self.goal_from)
        arrived = ~at_goal & on_goal
        # Without parking a robot may leave its goal again; it then gives its goal reward back,
        # so the goal reward of an episode is still paid once per robot and cannot be farmed.
        left = at_goal & ~on_goal
        returned = (new_cells == flat_starts) & (old_cells != flat_starts)
        rewards = np.full(new_cells.shape, self.move_reward)
        rewards[returned] = self.return_to_start_reward
        rewards[arrived] = self.goal_reward
        rewards[left] = -self.goal_reward
        if self.leave_goal_rewards is not None:
            rewards[left] += np.broadcast_to(self.leave_goal_rewards, left.shape)[left]
        rewards[collided] = self.collision_reward

        now_at_goal = at_goal | arrived if self.park_at_goal else on_goal
        terminated = now_at_goal.all(axis=1)
        if self.terminate_on_collision:
            terminated |= collided.any(axis=1)
        if self.terminate_on_hit and self.reservations is not None:
            # A reserved robot moving onto a robot's cell: undoing the robot's move cannot help.
            terminated |= (self.reservations.holders(t[:, None] + 1, new_cells) != FREE).any(axis=1)
        truncated = ~terminated & (elapsed + 1 >= self.max_episode_steps)
        return GridStep(new, rewards, collided, now_at_goal, terminated, truncated)

    def _shaping_reward(self) -> float:
        """The potential-based shaping term of the last step, if shaping is on (else 0)."""
        if not self.reward_shaping:
            return 0.0
        # Zero potential at the goal only: a crash keeps the potential of the cell the robot
        # stopped in, so crashing far from the goal cannot pay.
        next_potential = self._potential(self._positions)
        shaping = self.shaping_gamma * next_potential - self._current_potential
        self._current_potential = next_potential
        return shaping

    def robot_shaping_rewards(self) -> np.ndarray:
        """Each robot's share of the last step's shaping term, ``gamma * phi_i(s') - phi_i(s)``
        with ``phi_i`` minus its distance to goal; they sum to the joint term. Zeros without shaping."""
        if not self.reward_shaping:
            return np.zeros(self.n_robots)
        robots = np.arange(self.n_robots)
        before = self._distances[robots, self._previous_positions[:, 0], self._previous_positions[:, 1]]
        after = self._distances[robots, self._positions[:, 0], self._positions[:, 1]]
        return -self.shaping_gamma * after + before

    def render(self) -> str | np.ndarray | None:
        if self.render_mode == "ansi":
            return render_text(self.grid, self.blocked, self.reservations, self.goals, self._positions, self._t)
        if self.render_mode == "rgb_array":
            return render_image(self.grid, self.blocked, self.goals, self._positions)
        return None

    # --- internals ----------------------------------------------------------------------------
    def _restore(self, positions: np.ndarray, at_goal: np.ndarray, elapsed: int) -> None:
        """Put the env in the state it had ``elapsed`` steps into an episode (for search)."""
        self._positions = np.array(positions, dtype=np.int64).reshape(self.n_robots, 2)
        self._previous_positions = self._positions
        self._at_goal = np.array(at_goal, dtype=bool)
        self._current_potential = self._potential(self._positions)
        self._t, self._elapsed = self.start_time + elapsed, elapsed

    @property
    def positions(self) -> np.ndarray:
        """Current ``(row, col)`` of every robot (a copy)."""
        return self._positions.copy()

    @property
    def shortest_distances(self) -> np.ndarray:
        """Each robot's shortest-path distance from its start to its goal around the obstacles
        and static reserved cells, alone: a lower bound on its steps, and their maximum on any
        joint solution's."""
        return self._distances[np.arange(self.n_robots), self.starts[:, 0], self.starts[:, 1]].copy()

    @property
    def at_goal(self) -> np.ndarray:
        """Which robots have reached their goals (a copy)."""
        return self._at_goal.copy()

    @property
    def t(self) -> int:
        """The absolute time step (``start_time`` at reset)."""
        return self._t

    def _index_starts_and_goals(self) -> None:
        cols = self.grid.shape[1]
        self._flat_starts = self.starts[:, 0] * cols + self.starts[:, 1]
        self._flat_goals = self.goals[:, 0] * cols + self.goals[:, 1]

    def _robot_clashes(self, old_cells: np.ndarray, new_cells: np.ndarray) -> np.ndarray:
        """Which robots share a cell or swap cells with another, from flat cell indices
        ``(episodes, robots)``."""
        if self.n_robots == 1:
            return np.zeros(new_cells.shape, dtype=bool)
        same_cell = new_cells[:, :, None] == new_cells[:, None, :]
        swapped = (new_cells[:, :, None] == old_cells[:, None, :]) & (old_cells[:, :, None] == new_cells[:, None, :])
        return ((same_cell | swapped) & self._off_diagonal).any(axis=2)

    def _potential(self, positions: np.ndarray) -> float:
        return float(self.potentials(positions[None])[0])

    def potentials(self, positions: np.ndarray) -> np.ndarray:
        """The shaping potential (minus the robots' summed distances to their goals) of each
        episode of a batch of positions ``(episodes, robots, 2)``, as floats."""
        distances = self._distances[self._robot_index, positions[..., 0], positions[..., 1]]
        return -distances.sum(axis=-1).astype(np.float64)

    def _observation(self) -> np.ndarray:
        return self.encoder.encode(self._positions, self._t)

    def _info(self, collided: np.ndarray) -> dict[str, Any]:
        # Kept small: SB3's DummyVecEnv deep-copies every info dict at every step.
        return {"positions": self._positions, "collided": collided, "is_success": bool(self._at_goal.all())}
