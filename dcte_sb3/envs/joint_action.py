"""Several robots moved by one joint action: the centralized replanning stage of DCTE.

===================  =========================================================================
action space         ``Discrete(5 ** n)``: each robot has 0 up, 1 down, 2 left, 3 right, 4 stop,
                     and robot k (1-based) is base-5 digit k-1 of the action number (the paper's
                     Algorithm 1, :mod:`dcte_sb3.envs.codec`)
observation space    ``Box(float32)``: the encoder's features of each robot, robot 1 first
rewards (paper)      summed over robots: +1 a robot reaching its goal; 0 a free move or a stop;
                     -1 for each robot in a collision (obstacle, map edge, reserved cell,
                     another robot in the same cell or swapping cells with it); -1 a robot
                     stepping back onto its start
dynamics             robots that reached their goal stay there and still occupy the cell
                     (with ``park_at_goal=False`` they may leave again, giving back their goal
                     reward); a colliding robot's move is undone
termination          all robots at their goals at once, or any collision when
                     ``terminate_on_collision``, or a reservation running into a robot when
                     ``terminate_on_hit``
truncation           after ``max_episode_steps`` (default 2 x longest shortest distance + 10)
info                 ``positions``, ``collided`` (per robot), ``is_success`` (``env.at_goal``, ``env.t``)
===================  =========================================================================

The options are those of :class:`~dcte_sb3.envs.SingleRobotGridEnv`; with shaping, Phi is summed
over robots.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.world.grid import Cell

N_ROBOT_ACTIONS = 5


class JointActionGridEnv(GridWorldEnv):
    """``len(starts)`` robots on ``grid`` (True = obstacle); see the module docstring."""

    def __init__(self, grid: object, starts: Sequence[Cell], goals: Sequence[Cell], **options: Any) -> None:
        super().__init__(grid, starts, goals, **options)
        self.action_space = spaces.Discrete(N_ROBOT_ACTIONS**self.n_robots)
        self._places = N_ROBOT_ACTIONS ** np.arange(self.n_robots, dtype=np.int64)

    def robot_moves(self, action: int) -> np.ndarray:
        # decode_joint_actions without its range checks: step has checked the action
        return (action // self._places) % N_ROBOT_ACTIONS

    def robot_moves_batch(self, actions: np.ndarray) -> np.ndarray:
        return (np.asarray(actions, dtype=np.int64)[:, None] // self._places) % N_ROBOT_ACTIONS
