"""Stage 2 of DCTE: central detection of space-time conflicts between the robots' paths."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

from dcte_sb3.plans.plan import Conflict, Plan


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


def conflicts_by_partner(plan: Plan, robot: int) -> Counter[int]:
    """How many conflicts ``robot`` has with each other robot, as :func:`detect_conflicts` counts them."""
    return conflict_counts(cell_ids(positions_over_time(plan)), robot)


def cell_ids(positions: np.ndarray) -> np.ndarray:
    """``positions[..., (row, col)]`` as one integer per cell, so that comparing cells is one
    comparison instead of two and an ``all``."""
    return positions[..., 0] * _ID_ROW + positions[..., 1]


_ID_ROW = 1 << 20  # more columns than any grid has


def conflict_counts(ids: np.ndarray, robot: int) -> Counter[int]:
    """:func:`conflicts_by_partner` over a plan's :func:`cell_ids` of :func:`positions_over_time`.

    Only the robot's own column is compared with the others (time x robots rather than time x
    robots x robots), since stage 4 asks this once per candidate cut of every path, with the
    others' columns unchanged between the cuts.
    """
    mine = ids[:, robot]
    vertex = ids == mine[:, None]
    now, later = ids[:-1], ids[1:]
    moved = now != later
    swap = (now == later[:, robot][:, None]) & (later == now[:, robot][:, None]) & moved & moved[:, robot][:, None]
    counts = vertex.sum(axis=0) + swap.sum(axis=0)
    counts[robot] = 0
    return Counter({int(partner): int(counts[partner]) for partner in np.nonzero(counts)[0]})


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


def split_cluster(cluster: Sequence[int], conflicts: Sequence[Conflict], max_robots: int) -> list[tuple[int, ...]]:
    """The groups of at most ``max_robots`` robots that replan a cluster jointly this round.

    Conflicts are taken in time order: a conflict between two robots not yet grouped starts a
    group, one between a grouped robot and a free one adds the free robot while its group has
    room, and any other waits for a later round, when conflict detection runs again on the
    spliced paths. Groups are disjoint, so they can replan side by side; robots outside every
    group keep their current paths this round.
    """
    if max_robots < 2:
        raise ValueError(f"max_robots must be at least 2 (a joint replanning needs two robots), got {max_robots}")
    members = set(cluster)
    group_of: dict[int, int] = {}
    groups: list[list[int]] = []
    for conflict in sorted(conflicts, key=lambda c: (c.t, c.robots)):
        a, b = conflict.robots
        if a not in members or b not in members:
            continue
        if a not in group_of and b not in group_of:
            group_of[a] = group_of[b] = len(groups)
            groups.append([a, b])
        elif (a in group_of) != (b in group_of):
            grouped, free = (a, b) if a in group_of else (b, a)
            group = groups[group_of[grouped]]
            if len(group) < max_robots:
                group.append(free)
                group_of[free] = group_of[grouped]
    return [tuple(sorted(group)) for group in groups]
