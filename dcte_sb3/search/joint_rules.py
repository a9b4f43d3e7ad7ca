"""A grid env's joint rules over flat cell indices, and the checks of a given joint plan or
step by them: the rules :mod:`~dcte_sb3.search.joint_states` expands its searches by.

* :class:`JointRules`: one step of the env's joint dynamics for many states at once;
* :func:`is_valid_joint_plan` and :func:`colliding_steps` check a given plan;
* :func:`safe_actions` the next step's joint actions from the env's current state (one step
  looked at, nothing searched).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.envs.reservations import FREE
from dcte_sb3.world.grid import MOVES

# Transitions (states x joint actions) expanded at once: bounds a search's memory to some tens of MB.
_CHUNK_TRANSITIONS = 1_000_000


def is_valid_joint_plan(env: GridWorldEnv, positions: Sequence[np.ndarray]) -> bool:
    """Whether ``positions[t][i]`` (robot i's ``(row, col)`` at step t, from ``env``'s reset
    state) is an episode ``env`` could play: within its step limit, a stop or one move per robot
    and step, no collision (:func:`colliding_steps`), and success at the last step and not before.
    The reset state alone is a plan of no step where it is a success already."""
    cells = np.asarray(positions, dtype=np.int64)
    if cells.ndim != 3 or not 1 <= len(cells) <= env.max_episode_steps + 1 or cells.shape[1:] != (env.n_robots, 2):
        return False
    if not (cells[0] == env.starts).all() or ((cells < 0) | (cells >= env.grid.shape)).any():
        return False
    counts = env.start_time + np.arange(len(cells))[:, None] >= env.goal_from
    done = ((cells == env.goals).all(axis=2) & counts).all(axis=1)
    return bool(done[-1] and not done[:-1].any() and not colliding_steps(env, cells).any())


def safe_actions(env: GridWorldEnv) -> Callable[[], np.ndarray]:
    """A check of ``env``'s current state: which joint actions take its robots one step on with
    no collision, by the rules the search expands by (one step looked at, nothing searched)."""
    rules = JointRules.of(env)

    def check() -> np.ndarray:
        ok, _ = rules.transitions(rules.flat(env.positions)[None, :], env.t)
        return ok[0]

    return check


def colliding_steps(env: GridWorldEnv, positions: Sequence[np.ndarray]) -> np.ndarray:
    """For each step of ``positions`` (cells in the grid, one row per step, from the env's
    ``start_time``): whether the env would not take its robots there without a collision: a
    move that is no action of the env, a wall or static reserved cell, two robots sharing or
    swapping cells, a reserved cell or a swap with its holder, or a robot parked on its goal
    that moves. All steps at once, with the rules :func:`fewest_steps_to_success` expands by."""
    cells = np.asarray(positions, dtype=np.int64)
    rules = JointRules.of(env)
    flat = (cells[..., 0] + 1) * (env.grid.shape[1] + 2) + cells[..., 1] + 1
    old, new = flat[:-1], flat[1:]
    step = np.abs(cells[1:] - cells[:-1]).sum(axis=2)
    bad = (step > 1) | rules.walls[new]
    if not (rules.offsets == 0).any(axis=0).all():
        bad |= step == 0  # an env without a stop action
    if rules.park_at_goal:
        parked = env.start_time + np.arange(len(old))[:, None] >= rules.goal_from
        bad |= (old == rules.goals) & parked & (new != old)
    colliding = bad.any(axis=1)
    for i in range(env.n_robots):
        for j in range(i + 1, env.n_robots):
            colliding |= (new[:, i] == new[:, j]) | ((new[:, i] == old[:, j]) & (new[:, j] == old[:, i]))
    if rules.layers is not None:
        t = env.start_time + np.arange(len(old))
        now = rules.layers[np.minimum(t, len(rules.layers) - 1)]
        then = rules.layers[np.minimum(t + 1, len(rules.layers) - 1)]
        rows = np.arange(len(old))[:, None]
        holder = now[rows, new]
        colliding |= (then[rows, new] != FREE).any(axis=1)
        colliding |= ((new != old) & (holder != FREE) & (holder == then[rows, old])).any(axis=1)
    return colliding


@dataclass(frozen=True)
class JointRules:
    """An env's rules over flat indices into its grid padded by one cell of wall, so that a move
    off the map is a wall lookup like any other."""

    walls: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    offsets: np.ndarray  # (joint actions, robots): each robot's step in flat indices
    park_at_goal: bool
    goal_from: np.ndarray  # per robot, the first step its goal counts (``GridWorldEnv.goal_from``)
    layers: np.ndarray | None  # the reservations' holders, one flat row per step
    distances: np.ndarray  # (robots, cells): each robot's distance to its goal
    chunk: int  # states expanded at once
    width: int  # columns of the padded grid

    @classmethod
    def of(cls, env: GridWorldEnv) -> JointRules:
        width = env.grid.shape[1] + 2
        moves = np.array([env.robot_moves(action) for action in range(int(env.action_space.n))])
        layers = None
        if env.reservations is not None:
            layers = np.pad(env.reservations.holder, ((0, 0), (1, 1), (1, 1)), constant_values=FREE)
            layers = layers.reshape(len(layers), -1)
        # cells a robot cannot reach its goal from (-1) count 0: still a lower bound
        distances = np.pad(np.maximum(env._distances, 0), ((0, 0), (1, 1), (1, 1))).reshape(env.n_robots, -1)
        return cls(
            walls=env._walls.ravel(),
            starts=(env.starts[:, 0] + 1) * width + env.starts[:, 1] + 1,
            goals=(env.goals[:, 0] + 1) * width + env.goals[:, 1] + 1,
            offsets=MOVES[moves, 0] * width + MOVES[moves, 1],
            park_at_goal=env.park_at_goal,
            goal_from=env.goal_from.copy(),
            layers=layers,
            distances=distances,
            chunk=max(1, _CHUNK_TRANSITIONS // len(moves)),
            width=width,
        )

    def flat(self, cells: Sequence[tuple[int, int]]) -> np.ndarray:
        """The robots' ``(row, col)`` cells as flat indices into the padded grid."""
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return (cells[:, 0] + 1) * self.width + cells[:, 1] + 1

    @property
    def static_from(self) -> int:
        """The first step (the env's clock, like the reservations) from which no layer changes."""
        return 0 if self.layers is None else len(self.layers) - 1

    def done(self, states: np.ndarray, t: int) -> np.ndarray:
        """Which states at step ``t`` have every robot on its goal, where it counts by then."""
        return ((states == self.goals) & (t >= self.goal_from)).all(axis=1)

    def transitions(self, states: np.ndarray, t: int) -> tuple[np.ndarray, np.ndarray]:
        """``new[s, a]``: the cells that joint action a takes state s to in the step from ``t``;
        ``ok[s, a]``: whether it gets there with no collision."""
        old = np.broadcast_to(states[:, None, :], (len(states), len(self.offsets), states.shape[1]))
        # robots parked on their goals do not move, whatever their action says; on a final goal
        # before it counts a robot cannot have parked (it would have met the reservation there)
        if self.park_at_goal:
            moving = (states != self.goals) | (t < self.goal_from)
        else:
            moving = np.ones_like(states, dtype=bool)
        new = old + self.offsets[None] * moving[:, None, :]
        ok = ~self.walls[new].any(axis=2)
        n_robots = states.shape[1]
        for i in range(n_robots):
            for j in range(i + 1, n_robots):
                ok &= new[..., i] != new[..., j]
                ok &= ~((new[..., i] == old[..., j]) & (new[..., j] == old[..., i]))
        if self.layers is not None:
            now = self.layers[min(t, len(self.layers) - 1)]
            then = self.layers[min(t + 1, len(self.layers) - 1)]
            ok &= ~(then[new] != FREE).any(axis=2)
            holder = now[new]
            ok &= ~((new != old) & (holder != FREE) & (holder == then[old])).any(axis=2)
        return ok, new

    def remaining(self, states: np.ndarray, staying: np.ndarray) -> np.ndarray:
        """A lower bound on what each state's robots still pay: the distances to their goals."""
        robots = np.arange(states.shape[1])
        moving = (staying[:, None] >> robots) & 1 == 0
        return (self.distances[robots, states] * moving).sum(axis=1)
