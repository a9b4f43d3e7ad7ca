"""Stage 4 of DCTE: splice replanned segments into the paths, then drop needless waits and loops."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dcte_sb3.plans.conflicts import cell_ids, conflict_counts, positions_over_time
from dcte_sb3.plans.plan import Path, Plan
from dcte_sb3.world.grid import Cell


def splice_paths(
    plan: Plan,
    robots: Sequence[int],
    t_start: int,
    t_end: int,
    segments: Sequence[Path],
    ends: Sequence[int] = (),
) -> Plan:
    """Replace steps ``t_start..t_end`` of each robot in ``robots`` by its replanned segment.

    ``segments[k]`` must run from robot ``robots[k]``'s cell at ``t_start`` to its cell at
    ``t_end``, or at ``ends[k]`` when ``ends`` is given (a :class:`CollisionArea`'s
    ``robot_ends``); the rest of its path follows from that step on, earlier or later by the
    segment's change in length.
    """
    if len(robots) != len(segments):
        raise ValueError(f"{len(robots)} robots but {len(segments)} segments")
    if not 0 <= t_start <= t_end:
        raise ValueError(f"need 0 <= t_start <= t_end, got {t_start} and {t_end}")
    ends = tuple(ends) or (t_end,) * len(robots)
    if len(ends) != len(robots) or not all(t_start <= end <= t_end for end in ends):
        raise ValueError(f"need one end in t_start..t_end ({t_start}..{t_end}) per robot, got {list(ends)}")
    paths = list(plan.paths)
    for robot, segment, end in zip(robots, segments, ends):
        entry, leave = plan.position(robot, t_start), plan.position(robot, end)
        if not segment or segment[0] != entry or segment[-1] != leave:
            raise ValueError(
                f"robot {robot + 1}: the segment must run from {list(entry)} to {list(leave)}, "
                f"got {[list(c) for c in segment[:1]]} ... {[list(c) for c in segment[-1:]]}"
            )
        path = tuple(paths[robot])
        # A robot whose path ends before t_start is parked on its last cell: pad it up to t_start,
        # so that its segment starts at t_start, in step with the other robots' segments.
        before = path[:t_start] + (path[-1],) * (t_start - len(path))
        after = path[end + 1 :]
        paths[robot] = before + tuple(segment) + after
    return Plan(tuple(paths))


def _with_path(plan: Plan, robot: int, path: Path) -> Plan:
    paths = list(plan.paths)
    paths[robot] = path
    return Plan(tuple(paths))


def remove_needless_waits(plan: Plan, max_passes: int = 10) -> Plan:
    """Shorten paths by dropping waits and revisits (loops) wherever that adds no conflict.

    A wait is ``path[t] == path[t + 1]``; a loop is a return to a cell visited earlier. Each
    candidate cut moves the rest of the path earlier, and is kept only if it gives the robot no
    conflict with any robot beyond those it had: trading one conflict for another would undo a
    joint replanning that just resolved the other, and the same conflict would come back round
    after round. Trailing waits on the goal are trimmed as well.
    """
    for _ in range(max_passes):
        changed = False
        for robot in range(plan.n_robots):
            shortened = _shorten_once(plan, robot)
            if shortened is not None:
                plan, changed = shortened, True
        if not changed:
            break
    return plan.trimmed()


def _shorten_once(plan: Plan, robot: int) -> Plan | None:
    path = plan.paths[robot]
    ids = cell_ids(positions_over_time(plan))
    baseline = conflict_counts(ids, robot)
    others_end = max((len(other) - 1 for index, other in enumerate(plan.paths) if index != robot), default=0)
    for first, second in revisit_cuts(path):
        cut = path[: first + 1] + path[second + 1 :]
        # The others' columns stay: the trial's cells are this plan's, up to the trial's horizon,
        # with the robot's own column replaced.
        horizon = max(len(cut) - 1, others_end)
        trial = ids[: horizon + 1].copy()
        own = cell_ids(np.asarray(cut, dtype=np.int64).reshape(-1, 2))
        trial[: len(own), robot] = own
        trial[len(own) :, robot] = own[-1]
        if not conflict_counts(trial, robot) - baseline:
            return _with_path(plan, robot, cut)
    return None


def revisit_cuts(path: Sequence[Cell]) -> list[tuple[int, int]]:
    """``(first, second)`` for each return of ``path`` at step ``second`` to the cell it was on at
    step ``first`` (a wait when ``second == first + 1``), longest first: a loop removes more than
    the waits inside it. ``path[: first + 1] + path[second + 1 :]`` is the path without it."""
    last_seen: dict[Cell, int] = {}
    cuts: list[tuple[int, int]] = []
    for t, cell in enumerate(path):
        if cell in last_seen:
            cuts.append((last_seen[cell], t))
        last_seen[cell] = t
    return sorted(cuts, key=lambda cut: cut[0] - cut[1])
