"""Stage 2 of DCTE: central detection of space-time conflicts between the robots' paths."""

from __future__ import annotations

import numpy as np

from dcte_sb3.pipeline.plan import Conflict, Plan


def positions_over_time(plan: Plan, horizon: int | None = None) -> np.ndarray:
    """``positions[t, i] = (row, col)`` of robot i at step t, for t = 0..horizon; robots stay on their goals."""
    horizon = plan.horizon if horizon is None else horizon
    positions = np.empty((horizon + 1, plan.n_robots, 2), dtype=np.int64)
    for robot, path in enumerate(plan.paths):
        cells = np.asarray(path, dtype=np.int64).reshape(-1, 2)[: horizon + 1]
        positions[: len(cells), robot] = cells
        positions[len(cells) :, robot] = cells[-1]
    return positions


def detect_conflicts(plan: Plan) -> list[Conflict]:
    """Every vertex and swap conflict between every pair of paths, in time order.

    Paths that cross in space but not in time are safe: only a shared cell at the same step
    (vertex) or two robots exchanging cells in one step (swap) is a conflict.
    """
    positions = positions_over_time(plan)
    conflicts: list[Conflict] = []
    if plan.n_robots < 2:
        return conflicts
    same = (positions[:, :, None, :] == positions[:, None, :, :]).all(axis=3)
    for t, i, j in zip(*np.nonzero(np.triu(same, k=1))):
        conflicts.append(Conflict("vertex", (int(i), int(j)), int(t), (tuple(map(int, positions[t, i])),)))
    now, later = positions[:-1], positions[1:]
    swapped = (now[:, :, None, :] == later[:, None, :, :]).all(axis=3) & (
        later[:, :, None, :] == now[:, None, :, :]
    ).all(axis=3)
    moved = (now != later).any(axis=2)
    swapped &= moved[:, :, None] & moved[:, None, :]
    for t, i, j in zip(*np.nonzero(np.triu(swapped, k=1))):
        cells = (tuple(map(int, now[t, i])), tuple(map(int, now[t, j])))
        conflicts.append(Conflict("swap", (int(i), int(j)), int(t), cells))
    return sorted(conflicts, key=lambda c: (c.t, c.robots, c.kind))


def cluster_conflicts(conflicts: list[Conflict]) -> list[tuple[int, ...]]:
    """Group robots into clusters: a robot in conflict with two others joins one cluster with both."""
    parent: dict[int, int] = {}

    def root(robot: int) -> int:
        parent.setdefault(robot, robot)
        while parent[robot] != robot:
            parent[robot] = parent[parent[robot]]
            robot = parent[robot]
        return robot

    for conflict in conflicts:
        a, b = (root(robot) for robot in conflict.robots)
        if a != b:
            parent[max(a, b)] = min(a, b)
    clusters: dict[int, list[int]] = {}
    for robot in parent:
        clusters.setdefault(root(robot), []).append(robot)
    return sorted(tuple(sorted(members)) for members in clusters.values())
