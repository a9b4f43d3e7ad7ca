"""One robot alone on the grid: the decentralized stage of DCTE.

===================  =========================================================================
action space         ``Discrete(4)``: 0 up (row - 1), 1 down (row + 1), 2 left (col - 1),
                     3 right (col + 1)
observation space    ``Box(float32)`` from the encoder named by ``observation`` (default
                     ``onehot``; ``relative`` is the paper-like one; see
                     :mod:`dcte_sb3.envs.observations`)
rewards (paper)      +1 reaching the goal; 0 a move into free space; -1 a collision with an
                     obstacle, the map edge, a static reserved cell or a space-time reservation
                     (the robot stays where it was); -1 stepping back onto the start cell
termination          at the goal, or at a collision when ``terminate_on_collision`` (default),
                     or when a reservation runs into the robot with ``terminate_on_hit``
truncation           after ``max_episode_steps`` (default 2 x shortest distance + 10)
info                 ``positions``, ``collided``, ``is_success`` (``env.at_goal`` and ``env.t`` too)
===================  =========================================================================

Options (keyword-only), shared with :class:`~dcte_sb3.envs.JointActionGridEnv`:

:param observation: encoder name, ``onehot`` | ``relative`` | ``window``.
:param observation_kwargs: extra encoder arguments, e.g. ``{"radius": 3}`` for ``window``.
:param time_feature: append the elapsed fraction of the step limit to the observation.
:param max_episode_steps: step limit of an episode.
:param terminate_on_collision: end the episode at a collision; else the robot stays in place.
:param terminate_on_hit: with ``terminate_on_collision=False``, still end the episode when a
    robot is hit: when a space-time reservation takes the cell the robot stands in (its move
    undone, or a stop), a collision that staying in place cannot undo. Without it the episode
    goes on from a state no plan may pass through, and on stage 3's windows the learner's best
    return then came from plans that were run into (benchmarks/notes/).
:param park_at_goal: a robot that reaches its goal stays there (default, the paper). With
    ``False`` it may leave again, to let another pass: leaving costs back its goal reward, and
    the episode ends when every robot stands on its goal at once (for joint replanning, where a
    robot parked on its goal can be the one that must step aside).
:param reward_shaping: add potential-based shaping ``F = shaping_gamma * Phi(s') - Phi(s)`` with
    ``Phi = -(shortest-path distance to the goal)``, summed over robots; the goal has ``Phi = 0``
    and a crash keeps the potential of the cell where the robot stopped (a zero potential there
    would pay for crashing far from the goal). Why the optimum stays a shortest path:
    with ``shaping_gamma`` equal to the agent's gamma, every return shifts by ``-Phi(s0)`` plus
    ``gamma**T * Phi(s_T)``, which is zero at the goal and only lowers crash returns, so the
    optimal policy is unchanged (Ng, Harada and Russell, 1999; truncated episodes must bootstrap,
    as SB3's replay buffers do through ``TimeLimit.truncated``). With the default
    ``shaping_gamma=1``, F is +1 per step that brings a robot closer and -1 per step away (BFS
    distances of neighbouring cells differ by exactly one); a shortest path earns the largest F
    at every step and the goal reward at the earliest step, so it is still optimal for one robot,
    and for several robots the undiscounted shaped return differs from the paper's by the
    constant ``-Phi(s0)``. The exact form keeps DQN's action gaps as small as in the sparse task
    (about ``gamma**d * (1 - gamma**2)`` at distance d); the default makes them about 2, which is
    why the tuned preset uses it (see ``benchmarks/notes/``).
:param shaping_gamma: the discount used in F: the agent's gamma for exact invariance, or 1.
:param goal_reward, move_reward, collision_reward, return_to_start_reward: the paper's +1, 0,
    -1, -1, for ablations.
:param leave_goal_rewards: per robot, a reward added when it leaves its goal (on top of giving
    its goal reward back; ``park_at_goal=False`` only). Joint replanning gives one to a robot
    that has rested on its goal before the window: leaving it there costs the plan every step it
    had rested, which the paper's rewards, with no cost per step, cannot tell apart from a
    short detour of another robot.
:param static_reserved: cells that count as obstacles (a bool mask or a list of cells): the paper
    turns confirmed paths and a safety margin around them into obstacles.
:param reservations: :class:`~dcte_sb3.envs.SpaceTimeReservations`, cells taken at given steps.
:param start_time: absolute step at reset, to align with the reservations.
:param final_goals: per robot, whether its goal is where it stays for good once the episode is
    over (the end of its whole path, not a window's exit): such a goal counts as reached only
    from the step after the last at which a reservation holds it (``env.goal_from``), since a
    robot resting there then would be run into; a goal reserved for good is refused. The
    default episode limit grows by that wait. Stage 3 sets it for a robot replanning alone
    around another's held path, which may cross its goal after it arrives.
:param goals_held_to: per robot, the step (the env's clock) to which it stays on its goal once
    there, such as the end of a window whose exit it is: its goal counts as reached only from
    the step after the last at which a reservation holds it up to that step, since a robot
    waiting there would be run into. Stage 3's ``hold_local_goals``.
:param render_mode: ``ansi`` or ``rgb_array``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.world.grid import Cell


class SingleRobotGridEnv(GridWorldEnv):
    """One robot from ``start`` to ``goal`` on ``grid`` (True = obstacle); see the module docstring.

    :param exploring_starts: the probability that an episode starts on a random free cell no
        farther from the goal than ``start`` (every cell of a shortest path is one; never the
        goal itself) instead of on ``start``: exploring starts (Sutton and Barto), for training,
        so that the far end of a long path is visited before the near end is learned. The draw
        uses the env's own generator (``reset(seed=...)``); ``env.starts`` is the episode's
        start. Not with ``reservations``, whose cells at the first step a random start could
        stand in.
    """

    def __init__(self, grid: object, start: Cell, goal: Cell, *, exploring_starts: float = 0.0, **options: Any) -> None:
        if isinstance(exploring_starts, bool) or not 0.0 <= exploring_starts <= 1.0:
            raise ValueError(f"exploring_starts must be a probability in [0, 1], got {exploring_starts!r}")
        if exploring_starts and options.get("reservations") is not None:
            raise ValueError("exploring_starts cannot be used with space-time reservations")
        super().__init__(grid, [start], [goal], **options)
        self.action_space = spaces.Discrete(4)
        self.exploring_starts = float(exploring_starts)
        self._start = self.starts.copy()
        # distance 0 is the goal, and unreachable cells (walls too) have -1
        distances = self._distances[0]
        self._exploring_cells = np.argwhere((distances > 0) & (distances <= distances[tuple(self._start[0])]))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        if not self.exploring_starts:
            return super().reset(seed=seed, options=options)
        # Seed first: the start is drawn with the env's own generator.
        super(GridWorldEnv, self).reset(seed=seed)
        start = self._start
        if self.np_random.random() < self.exploring_starts:
            start = self._exploring_cells[self.np_random.integers(len(self._exploring_cells))][None]
        self.starts = start.copy()
        return super().reset(seed=None, options=options)

    def robot_moves(self, action: int) -> np.ndarray:
        return np.array([action], dtype=np.int64)

    def robot_moves_batch(self, actions: np.ndarray) -> np.ndarray:
        return np.asarray(actions, dtype=np.int64).reshape(-1, 1)
