"""The multi-robot grid as a PettingZoo ``ParallelEnv``: one agent per robot, for MARL libraries.

===================  =========================================================================
agents               ``robot_1`` ... ``robot_n``
action spaces        ``Discrete(5)`` each: 0 up, 1 down, 2 left, 3 right, 4 stop (as one digit of
                     :class:`~dcte_sb3.envs.JointActionGridEnv`'s joint action)
observation spaces   the encoder's features of the agent's own robot (its row of the joint
                     env's observation, plus the time feature if on); ``cell``: ``Discrete``
rewards              each robot's own by the paper's rules, and its share of the shaping term
                     (``gamma * phi_i(s') - phi_i(s)``) with ``reward_shaping``; while every
                     agent is live, they sum to the joint env's reward
terminations         every live agent when the episode ends (all robots on their goals, or a
                     collision with ``terminate_on_collision``); with ``park_at_goal`` (the
                     default) also an agent whose robot has reached its goal, which then stays on
                     its cell as an obstacle to the others
truncations          every live agent after ``max_episode_steps``
infos                per agent: ``position``, ``collided``, ``at_goal``
===================  =========================================================================

The dynamics, options (observation, shaping, reservations, rewards) and rendering are those of
the joint env, which this env steps underneath: the same actions give the same trajectory.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from dcte_sb3.envs.joint_action import N_ROBOT_ACTIONS, JointActionGridEnv
from dcte_sb3.world.grid import STOP, Cell


class GridParallelEnv(ParallelEnv):
    """``len(starts)`` robots on ``grid`` (True = obstacle) as PettingZoo agents; see the module docstring.

    ``options`` are :class:`~dcte_sb3.envs.JointActionGridEnv`'s (``observation``,
    ``reward_shaping``, ``reservations``, ``park_at_goal``, ``render_mode``, ...).
    """

    metadata = {"name": "dcte_grid_parallel_v0", **JointActionGridEnv.metadata}

    def __init__(self, grid: object, starts: Sequence[Cell], goals: Sequence[Cell], **options: Any) -> None:
        self.core = JointActionGridEnv(grid, starts, goals, **options)
        self.render_mode = self.core.render_mode
        self.possible_agents = [f"robot_{robot + 1}" for robot in range(self.core.n_robots)]
        self.agents: list[str] = []
        self._index = {agent: robot for robot, agent in enumerate(self.possible_agents)}
        # One space object per agent, so that each can be seeded on its own.
        encoder = self.core.encoder
        self._observation_spaces = {agent: encoder.robot_observation_space() for agent in self.possible_agents}
        self._action_spaces = {agent: spaces.Discrete(N_ROBOT_ACTIONS) for agent in self.possible_agents}

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.core.reset(seed=seed, options=options)
        if seed is not None:
            for robot, agent in enumerate(self.possible_agents):
                self._action_spaces[agent].seed(seed + robot)
                self._observation_spaces[agent].seed(seed + robot)
        self.agents = list(self.possible_agents)
        collided = np.zeros(self.core.n_robots, dtype=bool)
        return self._observations(), self._infos(collided)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        missing = [agent for agent in self.agents if agent not in actions]
        if missing:
            raise ValueError(f"no action for live agents {', '.join(missing)}")
        unknown = [agent for agent in actions if agent not in self.agents]
        if unknown:
            raise ValueError(f"actions for agents that are not live: {', '.join(map(str, unknown))}")
        moves = np.full(self.core.n_robots, STOP, dtype=np.int64)
        for agent, action in actions.items():
            if not self._action_spaces[agent].contains(np.int64(action)):
                raise ValueError(f"action {action!r} of {agent} is not in {self._action_spaces[agent]}")
            moves[self._index[agent]] = int(action)
        rewards, collided, terminated, truncated = self.core.move_robots(moves)
        rewards = rewards + self.core.robot_shaping_rewards()
        at_goal = self.core.at_goal
        live = self.agents
        observations = self._observations()
        infos = self._infos(collided)
        done_alone = at_goal if self.core.park_at_goal else np.zeros_like(at_goal)
        terminations = {agent: terminated or bool(done_alone[self._index[agent]]) for agent in live}
        truncations = {agent: truncated for agent in live}
        self.agents = [agent for agent in live if not (terminations[agent] or truncations[agent])]
        return (
            {agent: observations[agent] for agent in live},
            {agent: float(rewards[self._index[agent]]) for agent in live},
            terminations,
            truncations,
            {agent: infos[agent] for agent in live},
        )

    def render(self) -> str | np.ndarray | None:
        return self.core.render()

    def close(self) -> None:
        self.core.close()

    def state(self) -> np.ndarray:
        """The joint env's observation of all robots: a global state for centralized critics."""
        return self.core.encoder.encode(self.core.positions, self.core.t)

    def _observations(self) -> dict[str, Any]:
        per_robot = self.core.encoder.encode_per_robot(self.core.positions, self.core.t)
        return {agent: per_robot[robot] for agent, robot in self._index.items()}

    def _infos(self, collided: np.ndarray) -> dict[str, dict]:
        positions, at_goal = self.core.positions, self.core.at_goal
        return {
            agent: {"position": positions[robot], "collided": bool(collided[robot]), "at_goal": bool(at_goal[robot])}
            for agent, robot in self._index.items()
        }


def parallel_env(grid: object, starts: Sequence[Cell], goals: Sequence[Cell], **options: Any) -> GridParallelEnv:
    """A :class:`GridParallelEnv`, PettingZoo's usual constructor name."""
    return GridParallelEnv(grid, starts, goals, **options)
