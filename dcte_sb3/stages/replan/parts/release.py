"""A confirmed robot released where the resolver plans a pair only without it
(``release_blockers``; the ``robot_released_by_resolver`` assist).

A pair's window may hold no joint plan at all while the other robots' paths are confirmed: on
an unseen 32 x 32 maze at 32 robots a pair's window was grown six times, and the search proved
each of them empty (issue 42). The pair was not the problem; a confirmed path was. Without a
search at solve time nothing proves that, but the resolver can say which path is in the way in
milliseconds: where its rollout fails on every area, it is rolled out again with each robot
whose path passes through the area left out of the reservations, one at a time. On the first
area where any of them gives a valid joint plan, the cheapest is kept and that robot is
released: its path is no longer held to, so the group's plan is in conflict with it, and the
next round replans the two (as ``unconfirm_blocker`` does by the search).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.stages.replan.parts.blocker import robots_in_area

#: the resolver's kept plan of an area with these robots left out of the confirmed paths, or
#: ``None`` (no valid plan); raises ``ValueError`` where the area has no joint env
PlanWithout = Callable[[CollisionArea, tuple[int, ...]], "GreedyRollout | None"]


@dataclass(frozen=True)
class Released:
    """The robot released, the area (and its index in the schedule) whose plan needed it left
    out, and that plan."""

    robot: int
    area_index: int
    area: CollisionArea
    plan: GreedyRollout


def released_blocker(
    plan: Plan, areas: Sequence[tuple[int, CollisionArea]], left_out: tuple[int, ...], plan_without: PlanWithout
) -> Released | None:
    """The first of ``areas`` (index, area) where leaving one more robot out of the confirmed
    paths, besides ``left_out``, gives a valid plan (``plan_without``): that robot, of the
    cheapest such plan (then the lowest number). ``None`` where no single robot does."""
    for index, area in areas:
        best: tuple[tuple[int, int], GreedyRollout] | None = None
        for robot in robots_in_area(plan, area, left_out):
            try:
                kept = plan_without(area, (*left_out, robot))
            except ValueError:  # no joint env without it either
                continue
            if kept is not None and (best is None or (kept.cost, robot) < best[0]):
                best = (kept.cost, robot), kept
        if best is not None:
            return Released(best[0][1], index, area, best[1])
    return None
