"""Exhaustive search over a grid env's joint states.

* :func:`shortest_solution` steps the env itself: the reference a learned joint plan is measured
  against on small windows (benchmarks/stage3_windows.py, tests);
* :func:`fewest_steps_to_success` is the same breadth-first search over whole layers of joint
  states in numpy, fast enough for stage 3 to ask, before it trains on a window, whether the
  window holds any joint plan at all (tested against :func:`shortest_solution`).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from dcte_sb3.envs.grid_world import GridWorldEnv
from dcte_sb3.envs.reservations import FREE
from dcte_sb3.world.grid import MOVES

#: Joint states one layer of :func:`fewest_steps_to_success` may hold before it gives up.
DEFAULT_MAX_STATES = 200_000
# Joint states expanded at once: bounds the search's memory to some tens of MB.
_CHUNK_TRANSITIONS = 1_000_000


class SearchLimitReached(RuntimeError):
    """The search would need more joint states than it was allowed: it decided nothing."""


def shortest_solution(env: GridWorldEnv) -> list[int] | None:
    """The fewest actions that take ``env`` from its reset state to success with no collision
    on the way (what a learned greedy rollout must do to count as solved), by breadth-first
    search over positions, arrivals and the clock; ``None`` when none exists within the env's
    ``max_episode_steps``. The search steps the env itself, so its dynamics, reservations and
    options are exactly the learner's. Meant for windows of a few robots and cells."""
    env.reset(seed=0)
    start = (env.positions.tobytes(), env.at_goal.tobytes(), 0)
    came_from: dict[tuple, tuple | None] = {start: None}
    frontier = deque([start])
    while frontier:
        state = frontier.popleft()
        positions, at_goal, steps = state
        if steps >= env.max_episode_steps:
            continue
        for action in range(int(env.action_space.n)):
            env._restore(np.frombuffer(positions, dtype=np.int64), np.frombuffer(at_goal, dtype=bool), steps)
            _, _, _, _, info = env.step(action)
            if np.any(info["collided"]):
                continue
            reached = (env.positions.tobytes(), env.at_goal.tobytes(), steps + 1)
            if reached in came_from:
                continue
            came_from[reached] = (state, action)
            if info["is_success"]:
                actions = []
                while came_from[reached] is not None:
                    reached, action = came_from[reached]
                    actions.append(action)
                return actions[::-1]
            frontier.append(reached)
    return None


def fewest_steps_to_success(env: GridWorldEnv, max_states: int = DEFAULT_MAX_STATES) -> int | None:
    """The fewest steps from ``env``'s reset state to success with no collision on the way, as
    :func:`shortest_solution` counts them, or ``None`` when no such plan exists within the env's
    ``max_episode_steps``: a proof that no learner can solve the env.

    It expands the set of joint states reachable at each step with every joint action at once,
    with the env's rules (walls and static reserved cells, robots sharing or swapping cells,
    vertex and swap conflicts with the reservations, robots parked on their goals). Once the
    reservations no longer change, stopping is always allowed, so the sets only grow; a set that
    stops growing there is final and the search ends early with ``None``.

    :param max_states: most joint states a step's set may hold.
    :raises SearchLimitReached: when a set would hold more.
    """
    rows, cols = env.grid.shape
    width = cols + 2
    # Flat indices into the grid padded by one cell of wall, so that a move off the map is a
    # wall lookup like any other.
    walls = env._walls.ravel()
    goals = (env.goals[:, 0] + 1) * width + env.goals[:, 1] + 1
    moves = np.array([env.robot_moves(action) for action in range(int(env.action_space.n))])
    offsets = MOVES[moves, 0] * width + MOVES[moves, 1]
    layers = None
    if env.reservations is not None:
        layers = np.pad(env.reservations.holder, ((0, 0), (1, 1), (1, 1)), constant_values=FREE)
        layers = layers.reshape(len(layers), -1)
    # the first step (the env's clock, like the reservations) from which no layer changes
    static_from = 0 if layers is None else len(layers) - 1
    states = ((env.starts[:, 0] + 1) * width + env.starts[:, 1] + 1)[None, :]
    if (states == goals).all():
        return 0
    for elapsed in range(env.max_episode_steps):
        t = env.start_time + elapsed
        chunk = max(1, _CHUNK_TRANSITIONS // len(offsets))
        reached = [
            _successors(states[i : i + chunk], offsets, walls, goals, env.park_at_goal, layers, t)
            for i in range(0, len(states), chunk)
        ]
        following = _unique_rows(np.concatenate(reached))
        if (following == goals).all(axis=1).any():
            return elapsed + 1
        if len(following) > max_states:
            raise SearchLimitReached(f"more than {max_states} joint states {elapsed + 1} steps in")
        # From the second step on, every state arrived past its reserved cells, so stopping is
        # allowed from it once the layers no longer change.
        if len(following) == 0 or (elapsed > 0 and t >= static_from and len(following) == len(states)):
            return None
        states = following
    return None


def _successors(
    states: np.ndarray,
    offsets: np.ndarray,
    walls: np.ndarray,
    goals: np.ndarray,
    park_at_goal: bool,
    layers: np.ndarray | None,
    t: int,
) -> np.ndarray:
    """The joint states that ``states`` (flat padded cells, one row per state) reach in the step
    from ``t`` with no collision, one row per (state, joint action) that makes none."""
    old = np.broadcast_to(states[:, None, :], (len(states), len(offsets), states.shape[1]))
    # robots parked on their goals do not move, whatever their action says
    moving = (states != goals) if park_at_goal else np.ones_like(states, dtype=bool)
    new = old + offsets[None] * moving[:, None, :]
    ok = ~walls[new].any(axis=2)
    n_robots = states.shape[1]
    for i in range(n_robots):
        for j in range(i + 1, n_robots):
            ok &= new[..., i] != new[..., j]
            ok &= ~((new[..., i] == old[..., j]) & (new[..., j] == old[..., i]))
    if layers is not None:
        now, then = layers[min(t, len(layers) - 1)], layers[min(t + 1, len(layers) - 1)]
        ok &= ~(then[new] != FREE).any(axis=2)
        holder = now[new]
        ok &= ~((new != old) & (holder != FREE) & (holder == then[old])).any(axis=2)
    return new[ok]


def _unique_rows(rows: np.ndarray) -> np.ndarray:
    return np.unique(rows, axis=0) if len(rows) else rows
