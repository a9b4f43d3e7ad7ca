"""The group held to the paths of its conflict partners that no other group replans
(``confirm_idle_partners``; the ``idle_partners_by_search`` assist).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from dcte_sb3.deadline import Deadline
from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.stages.replan.area import WindowRules
from dcte_sb3.stages.replan.search import search_area


@dataclass(frozen=True)
class HeldArea:
    """An area's joint env with the idle partners held to their paths, and what its search found."""

    env: JointActionGridEnv
    unconfirmed: tuple[int, ...]
    lowest_cost: int
    record: dict[str, Any]


def hold_idle_partners(
    area_env: functools.partial,
    rules: WindowRules,
    idle: Sequence[int],
    rested: tuple[int, ...],
    fewest_steps: int | None,
    deadline: Deadline | None = None,
) -> HeldArea | None:
    """The area with the ``idle`` partners' paths confirmed, if the search proves it holds a
    joint plan in ``fewest_steps`` (the area's without them); ``None`` if there are no idle
    partners, or no such plan. A longer plan is a harder learning problem: on room-32-32-4 at
    32 robots, held to them whatever the plan's length, 35 attempts gave up against 6 (benchmarks/notes/)."""
    if not idle or fewest_steps is None:
        return None
    unconfirmed = tuple(robot for robot in rules.unconfirmed if robot not in idle)
    record: dict[str, Any] = {}
    try:
        env = area_env(rules.options, rules.confirmed_paths_as, rules.safety_margin, unconfirmed)
    except ValueError:
        return None
    lowest_cost = search_area(env, record, int(env.shortest_distances.sum()), rested, deadline)
    if record.get("lowest_cost") is None or record["fewest_steps"] > fewest_steps:
        return None
    return HeldArea(env, unconfirmed, int(lowest_cost), record)
