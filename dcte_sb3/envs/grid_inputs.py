"""The checks of a grid env's inputs (each bad one is a ``ValueError`` that names it), and the
step from which each goal held to a step counts (``goals_held_from``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dcte_sb3.envs.reservations import FREE, SpaceTimeReservations
from dcte_sb3.world.grid import in_bounds


def static_mask(grid: np.ndarray, static_reserved: object | None) -> np.ndarray:
    """``static_reserved`` as a mask: either a bool array of the grid's shape or a list of cells."""
    mask = np.zeros_like(grid)
    if static_reserved is None:
        return mask
    array = np.asarray(static_reserved)
    if array.dtype == bool:
        if array.shape != grid.shape:
            raise ValueError(f"static_reserved mask has shape {array.shape}, the grid {grid.shape}")
        return array.copy()
    cells = array.astype(np.int64).reshape(-1, 2)
    outside = ((cells < 0) | (cells >= grid.shape)).any(axis=1)
    if outside.any():
        raise ValueError(f"static reserved cell {cells[outside][0].tolist()} is out of bounds")
    mask[cells[:, 0], cells[:, 1]] = True
    return mask


def check_robots(grid: np.ndarray, blocked: np.ndarray, starts: np.ndarray, goals: np.ndarray) -> None:
    """At least one robot, a goal for each, starts and goals on free cells and none shared."""
    n_robots = len(starts)
    if n_robots == 0:
        raise ValueError("at least one robot is needed")
    if len(goals) != n_robots:
        raise ValueError(f"{n_robots} starts but {len(goals)} goals")
    for robot in range(n_robots):
        for role, cell in (("start", starts[robot]), ("goal", goals[robot])):
            if not in_bounds(grid.shape, tuple(cell)):
                raise ValueError(f"robot {robot + 1} {role} {cell.tolist()} is out of bounds")
            if blocked[tuple(cell)]:
                raise ValueError(f"robot {robot + 1} {role} {cell.tolist()} is on an obstacle or reserved cell")
    for role, cells in (("start", starts), ("goal", goals)):
        if len(np.unique(cells, axis=0)) != n_robots:
            raise ValueError(f"two robots share a {role} cell")


def check_options(
    grid: np.ndarray,
    reservations: SpaceTimeReservations | None,
    start_time: int,
    render_mode: str | None,
    render_modes: Sequence[str],
    shaping_gamma: float,
) -> None:
    """The reservations fit the grid, the clock starts at a step, the render mode is known and
    the shaping discount is in (0, 1]."""
    if reservations is not None and reservations.shape != grid.shape:
        raise ValueError(f"reservations have shape {reservations.shape}, the grid {grid.shape}")
    if start_time < 0:
        raise ValueError(f"start_time must be non-negative, got {start_time}")
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode must be one of {list(render_modes)}, got {render_mode!r}")
    if not 0.0 < shaping_gamma <= 1.0:
        raise ValueError(f"shaping_gamma must be in (0, 1], got {shaping_gamma}")


def per_robot_rewards(rewards: Sequence[float] | None, n_robots: int) -> np.ndarray | None:
    """``leave_goal_rewards`` as one float per robot (``None`` stays ``None``)."""
    if rewards is None:
        return None
    array = np.asarray(rewards, dtype=float)
    if array.shape != (n_robots,):
        raise ValueError(f"leave_goal_rewards must give one reward per robot ({n_robots}), got {list(rewards)}")
    return array


def goals_held_from(
    goal_from: np.ndarray,
    goals: np.ndarray,
    goals_held_to: Sequence[int] | None,
    reservations: SpaceTimeReservations | None,
) -> np.ndarray:
    """``goal_from`` (per robot, the first step its goal counts) with each robot's goal held to
    step ``goals_held_to[i]`` (the env's clock): it counts only from the step after the last at
    which a reservation holds it up to then, since the robot stays on it that long."""
    if goals_held_to is None:
        return goal_from
    if len(goals_held_to) != len(goals):
        raise ValueError(f"goals_held_to must give one step per robot ({len(goals)}), got {list(goals_held_to)}")
    if reservations is None:
        return goal_from
    goal_from = goal_from.copy()
    for robot, until in enumerate(goals_held_to):
        row, col = goals[robot]
        last = min(int(until), reservations.horizon - 1)
        held = np.nonzero(reservations.holder[: last + 1, row, col] != FREE)[0]
        if len(held):
            goal_from[robot] = max(goal_from[robot], int(held[-1]) + 1)
    return goal_from
