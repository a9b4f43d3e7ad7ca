"""Exhaustive search over a grid env's joint states: the reference a learned joint plan is
measured against on small windows (benchmarks/stage3_windows.py, tests)."""

from __future__ import annotations

from collections import deque

import numpy as np

from dcte_sb3.envs.grid_world import GridWorldEnv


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
