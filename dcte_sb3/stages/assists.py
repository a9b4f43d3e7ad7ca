"""What a learned stage is told beyond its own experience: its assists, by name, on the record.

A learned stage's plan is always its learner's greedy rollout, but information that was not
learned shapes how the learner trains and when its training stops. Each such piece of
information is an *assist* named here. A stage declares the assists its configuration turns on
(:func:`declared_assists`), and its report lists them with how often each was used and the
seconds it took (``details["assists"]`` of each stage in ``result.json``; the run's total under
``result.json``'s ``assists``). There are four kinds:

- **single-robot distances** (:data:`SINGLE_ROBOT_DISTANCE`): one robot's breadth-first
  cost-to-go on the map, alone. A learned-MAPF method may take it as input (PRIMAL, SCRIMP and
  MAPF-GPT do) and the unassisted preset keeps them.
- **joint search at solve time** (:data:`JOINT_SEARCH`): an exhaustive search of a window's (or
  the whole problem's) joint states, whose answers steer the learner. The learned solvers of the
  field use an expert planner offline only; a run that uses one is labelled ``+search``
  (:func:`search_tag`).
- **an offline teacher** (:data:`OFFLINE_TEACHER`): a model pretrained on an exhaustive search's
  plans of other maps' windows, as the learned solvers of the field train on an expert's; no
  search at solve time, so no ``+search``.
- **plan checks** (:data:`PLAN_CHECK`): a validity check that edits the learner's own plan.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

SINGLE_ROBOT_DISTANCE: dict[str, str] = {
    "single_robot_distance_shaping": "rewards shaped by each robot's distance to its goal (+1 closer, -1 away)",
    "single_robot_distance_horizon": "an episode's step limit from the robots' distances to their goals",
    "single_robot_distance_budget": "stage 1's training budget grows with the robot's distance to its goal",
    "single_robot_distance_exploring_starts": "stage 1 explores from cells no farther from the goal than its start",
    "stop_at_single_robot_optimum": "a training stops once its greedy path is as short as the robot's distance",
    "stop_at_single_robot_lower_bound": "a training stops once its greedy plan costs the sum of the robots' distances",
}
JOINT_SEARCH: dict[str, str] = {
    "joint_search_feasibility": "an exhaustive joint search skips the windows it proves to hold no joint plan",
    "stop_at_search_optimum": "a training stops once its greedy plan costs the search's lowest sum of costs",
    "patience_from_search": "a training whose window's lowest cost the search found gets a longer patience",
    "exploration_from_search": "a training's initial exploration rate from the search's fewest joint steps",
    "robot_left_out_by_search": "the search picks a confirmed robot to leave out of the reservations",
    "robot_alone_by_search": "the search picks the robot that replans alone, and skips areas with none",
    "reroute_gated_by_search": "the search decides where robots are trained a way round a resting robot",
    "idle_partners_by_search": "the search decides where idle conflict partners are held to their paths",
}
OFFLINE_TEACHER: dict[str, str] = {
    "resolver_pretrained_on_search_plans": (
        "a joint resolver pretrained offline on an exhaustive search's plans of generated windows plans first"
    ),
    "robot_released_by_resolver": (
        "where the resolver plans a pair only with a confirmed robot left out, that robot is released to the next round"
    ),
}
PLAN_CHECK: dict[str, str] = {
    "waits_dropped_by_plan_check": "waits and loops dropped from the learned plan where a validity check allows",
    "resolver_actions_checked_one_step_ahead": (
        "the resolver's rollout takes its best joint action among those that collide with nothing in the next step"
    ),
}
ASSISTS: dict[str, str] = SINGLE_ROBOT_DISTANCE | JOINT_SEARCH | OFFLINE_TEACHER | PLAN_CHECK


def search_tag(assists: Iterable[str]) -> str:
    """``+search`` where any of ``assists`` is a joint search at solve time, else ``""``: the
    suffix of the run's label and of the stage-3 planner's name."""
    return "+search" if any(name in JOINT_SEARCH for name in assists) else ""


@dataclass
class AssistLog:
    """The assists one stage call declared, and how often and how long each was used.

    :param declared: the assists the stage's configuration turns on; using another one is a
        bug (the record would hide it), so :meth:`use` refuses it.
    """

    declared: tuple[str, ...]
    uses: dict[str, int] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = [name for name in self.declared if name not in ASSISTS]
        if unknown:
            raise ValueError(f"unknown assists {unknown}; known: {sorted(ASSISTS)}")

    def use(self, name: str, seconds: float = 0.0) -> None:
        if name not in self.declared:
            raise RuntimeError(f"assist {name!r} used but not declared (declared: {list(self.declared)})")
        self.uses[name] = self.uses.get(name, 0) + 1
        self.seconds[name] = self.seconds.get(name, 0.0) + seconds

    @contextmanager
    def timed(self, name: str) -> Iterator[None]:
        """Count one use of ``name`` with the seconds its block takes."""
        started = time.perf_counter()
        try:
            yield
        finally:
            self.use(name, time.perf_counter() - started)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """``{name: {"uses": n, "time_s": s}}`` for every declared assist, used or not."""
        return {
            name: {"uses": self.uses.get(name, 0), "time_s": round(self.seconds.get(name, 0.0), 4)}
            for name in self.declared
        }


def merge_assists(reports: Iterable[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """The run's assists over its stage reports (``to_dict`` forms): uses and seconds summed."""
    total: dict[str, dict[str, Any]] = {}
    for report in reports:
        for name, entry in (report.get("assists") or {}).items():
            merged = total.setdefault(name, {"uses": 0, "time_s": 0.0})
            merged["uses"] += int(entry.get("uses", 0))
            merged["time_s"] = round(merged["time_s"] + float(entry.get("time_s", 0.0)), 4)
    return dict(sorted(total.items()))


def declared_assists(stage: Any, agent: Any) -> tuple[str, ...]:
    """The assists a stage callable (a function, or a ``functools.partial`` of one, as Hydra's
    ``_partial_`` makes it) declares for ``agent``: the function's ``declared_assists(agent,
    **keywords)``, or none for a stage that declares nothing (a classical planner)."""
    func = getattr(stage, "func", stage)
    declare = getattr(func, "declared_assists", None)
    if declare is None:
        return ()
    return tuple(declare(agent, **getattr(stage, "keywords", {})))


def env_assists(options: Mapping[str, Any]) -> tuple[str, ...]:
    """The single-robot distance assists of a grid env built with ``options``: shaping where
    ``reward_shaping`` is on, and the horizon unless ``max_episode_steps`` sets one."""
    names = ["single_robot_distance_shaping"] if options.get("reward_shaping") else []
    if options.get("max_episode_steps") is None:
        names.append("single_robot_distance_horizon")
    return tuple(names)
