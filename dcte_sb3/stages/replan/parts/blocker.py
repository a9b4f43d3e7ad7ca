"""The robot left out of the confirmed paths where its path blocks the group (``unconfirm_blocker``,
``blocker_above_steps``; the ``robot_left_out_by_search`` assist).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

from dcte_sb3.deadline import Deadline
from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.stages.replan.area import window_env
from dcte_sb3.stages.replan.search import searched_plan
from dcte_sb3.stages.replan.settings import ConfirmedAs


def blocking_robot(
    problem: PlanningProblem,
    plan: Plan,
    area: CollisionArea,
    options: dict[str, Any],
    confirmed_paths_as: ConfirmedAs,
    safety_margin: int,
    partners: Sequence[int],
    deadline: Deadline | None = None,
) -> tuple[int, int] | None:
    """The confirmed robot without whose path ``area`` holds the shortest joint plan (by the
    search: the fewest joint steps, then the lowest sum of costs, then the lowest number), and
    that plan's joint steps, or ``None`` when leaving out no single robot gives one. Only robots
    that are in the area's cells at some step of its window (or rest there after their paths
    end) are tried."""
    best: tuple[tuple[int, int, int], int] | None = None
    for robot in robots_in_area(plan, area, partners):
        make_env = functools.partial(
            window_env, problem, plan, area, options, confirmed_paths_as, safety_margin, (*partners, robot)
        )
        searched = searched_plan(make_env, deadline=deadline)
        if searched is None:
            continue
        _, fewest, lowest = searched
        key = (fewest, lowest, robot)
        if best is None or key < best[0]:
            best = key, robot
    return None if best is None else (best[1], best[0][0])


def robots_in_area(plan: Plan, area: CollisionArea, left_out: Sequence[int]) -> list[int]:
    """The robots whose confirmed paths may block ``area``: those, besides its own and
    ``left_out``, in its cells at some step of its window (or resting there after their paths
    end), by number."""
    steps = range(area.t_start, max(area.robot_ends) + 1)
    return [
        robot
        for robot in range(plan.n_robots)
        if robot not in area.robots
        and robot not in left_out
        and any(area.contains(plan.position(robot, t)) for t in steps)
    ]


def unconfirm(details: dict[str, Any], partners: tuple[int, ...], blocker: int) -> tuple[int, ...]:
    """``partners`` and ``blocker``, whose path the group's areas no longer hold to, as recorded."""
    partners = (*partners, blocker)
    details["unconfirmed_blocker"] = blocker + 1
    details["unconfirmed"] = [robot + 1 for robot in partners]
    return partners
