"""Stage 3's knobs (:func:`dcte_sb3.stages.replan.replan_jointly`), each documented once, by
what it means, and checked when the settings are built.

``conf/pipeline/replan/joint_dqn.yaml`` sets them; the measurements behind the defaults are in
``benchmarks/notes/2026-12-24-experiment-log.md``. Knobs marked [search] need ``search_areas``
(the joint search at solve time): settings that turn one on without it are refused in one line.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Literal

ConfirmedAs = Literal["reservations", "static", "both"]
HeldExits = Literal["none", "unmoved", "all"]
HELD_EXITS = ("none", "unmoved", "all")


#: The knobs that need the joint search ([search]), and the part (``conf/pipeline/replan/parts/``)
#: whose group switches each.
SEARCH_PARTS = {
    "alone_attempts": "alone",
    "alone_first": "alone",
    "reroute_around_rest": "reroute",
    "unconfirm_blocker": "blocker",
    "confirm_idle_partners": "idle_partners",
    "initial_exploration_per_step": "search_steering",
    "patience_above_lowest": "search_steering",
}


@dataclass(frozen=True)
class JointReplanSettings:
    """How :func:`~dcte_sb3.stages.replan.replan_jointly` replans one group.

    The training budget of an attempt is the agent's ``joint_timesteps``, meant for a pair in a
    5 x 5 area, times ``robots - 1`` and times the area's cells over 25 (never less than once).
    """

    margin: int = 2
    """Cells and steps the area reaches beyond the conflicts on the first attempt."""
    growth: int = 1
    """Added to ``margin`` after every ``seeds_per_area`` attempts."""
    max_attempts: int = 3
    """Joint trainings that learn no plan before the group splits (``alone_attempts``) or, with
    none, is reported as failed; 0 with ``alone_attempts``: only robots alone."""
    max_areas: int = 6
    """Areas tried before the group is reported as failed. An area the search proves to hold no
    joint plan (or without a joint env, e.g. two robots start on one cell) is left untrained for
    the next larger one, and is no attempt."""
    seeds_per_area: int = 2
    """Attempts, each with its own seed, on one area before it grows."""
    alone_attempts: int = 1
    """[search] Trainings of one robot alone once the joint ones are spent (``max_attempts``
    that learned nothing, or ``max_areas`` tried): over the areas again from the first, the robot
    whose plan alone the search finds cheapest for the window trains alone in the area (the joint
    env of one robot: 5 actions), the group's other robots held to their current paths like
    confirmed ones (the attempt record's ``alone``); an area where no robot has a plan alone is
    left untrained (0: never alone)."""
    alone_first: bool = False
    """[search] A group's first training goes to one robot alone (as above) where the search
    finds its window plan as cheap as the group's cheapest joint plan and in at most
    ``alone_first_max_steps`` steps. It is none of ``max_attempts``: if it learns nothing, the
    group trains on the same area next."""
    alone_first_max_steps: int | None = 7
    """The most steps of the robot alone's plan for ``alone_first`` (``None``: any)."""
    confirmed_paths_as: ConfirmedAs = "reservations"
    """The other robots' confirmed paths as ``reservations`` (space-time), ``static`` obstacles
    (the paper) or ``both``."""
    safety_margin: int = 0
    """Cells around confirmed paths that also count as obstacles (``static``)."""
    hold_local_goals: HeldExits = "none"
    """Which windows hold each robot's exit (its cell at its end step) to its end step: the
    exit counts as reached only from the step after the last at which a confirmed path passes
    it up to then (the joint env's ``goals_held_to``). ``unmoved``: only windows whose robots
    all end where they start, whose plan of no step keeps them waiting there to their end steps
    (:func:`~dcte_sb3.stages.replan.area.window_segments`), so that it is no plan where another
    robot passes; ``all``: every window, and each robot of its plan that arrives before its end
    step waits on its exit to it, where a plan's segment otherwise ends on arrival and the rest
    of the robot's path comes earlier, unchecked against the others (stage 4 drops the waits where
    that adds no conflict); ``none``: the exits count from the window's start."""
    give_up_steps: int | None = 16000
    """An attempt that has not solved one greedy rollout after this many env steps per robot
    beyond the first ends there and the next attempt starts (``None``: each attempt trains its
    whole budget, which grows with the area)."""
    max_conflict_steps: int | None = 4
    """A window takes the group's conflicts up to this many steps after its first; the later ones
    are left to the next round (``None``: all)."""
    search_areas: bool = True
    """Search each area's joint states before training on it (the assists of
    :data:`~dcte_sb3.stages.assists.JOINT_SEARCH`): an area the search proves to hold no joint
    plan is left untrained, and the search's lowest sum of costs and fewest joint steps steer the
    training (``False``: no joint search; ``pipeline=dcte_unassisted``)."""
    reroute_around_rest: bool = True
    """[search] Where the first area with a joint plan has none as cheap that keeps the group's
    robots resting on their goals there (``resting_robots_stay``), first train each other robot
    of the group alone on the whole map, from a step of its path to its goal, with the goals of
    the robots resting by then blocked, as stage 1 trains (the attempt record's ``reroute``); if
    every such robot learns a way and together they add fewer steps to the plan than the area's
    cheapest plan would, those ways replace the rest of their paths and the resting robots keep
    their goals."""
    reroute_more_partners: int | None = 1
    """How many more robots than the current paths (the group aside) such ways may be in conflict
    with and still be kept (the record's ``partners`` lists both; ``None``: any)."""
    reroute_steps_per_partner: int | None = 4
    """One robot more than ``reroute_more_partners`` for every this many steps the ways save
    against the area's plan (``None``: none)."""
    drop_needless_waits: bool = True
    """Judge and keep each solved greedy plan without the waits and loops it does not need
    (``False``: as learned)."""
    stop_at_known_cost: bool = True
    """A training stops at once when its greedy plan costs the area's known lowest: the search's
    lowest sum of costs, or without the search the sum of the robots' own shortest paths
    (``False``: on its patience or budget only, as the joint DQN baseline does). The assists
    ``stop_at_search_optimum`` and ``stop_at_single_robot_lower_bound``."""
    patience_above_lowest: int | None = 4
    """[search] The early-stopping patience (checks without a better plan) of a training on an
    area whose lowest cost the search found, if longer than the agent's: such a training stops at
    once on a plan that cheap, so the longer patience only goes to plans above it (``None``: the
    agent's patience)."""
    rested_leave_reward: float = -3.0
    """The reward (``leave_goal_rewards``) of a robot that steps off the goal it has rested on
    before the window, besides giving its goal reward back (0: none), in an area whose cheapest
    plan keeps such robots on their goals (``resting_robots_stay`` in the attempt record; also
    when the search is off or undecided). Judged by the whole plan such a step costs every step
    of the rest, while the learner is rewarded for finishing early, not per step."""
    rested_return_reward: float | None = 0.0
    """The reward for stepping back onto the window start (``return_to_start_reward`` of the
    joint env; the paper's -1) in the attempts that have ``rested_leave_reward``; ``None``: the
    agent's there too."""
    confirm_idle_partners: bool = False
    """[search] Hold the group to the current paths of its conflict partners that no other group
    replans this round, as confirmed paths, on every area where the search finds a joint plan
    with them in as few joint steps as without them; elsewhere, and for the partners other groups
    replan, the partners are left out (``False``: every partner is left out)."""
    initial_exploration_per_step: float | None = 0.1
    """[search] An attempt's initial exploration rate per joint step of its area's shortest plan
    (the search's ``fewest_steps``), at most the agent's; the agent's where the search is
    undecided, and where the learner is rewarded against stepping off a rested goal (a detour to
    find). ``None``: the agent's everywhere."""
    unconfirm_blocker: bool = True
    """[search] Where the search proves that no area holds a joint plan, nor a plan for any robot
    of the group alone, with the other robots' paths confirmed, leave out of them the one robot
    without whose path the first area holds the shortest joint plan (the record's
    ``unconfirmed_blocker``), and go over the areas again. The group's plan is then in conflict
    with that robot, and a later round replans the two."""
    blocker_above_steps: int | None = 9
    """With ``unconfirm_blocker``, also where the first area's shortest joint plan with the
    others' paths confirmed takes more than this many joint steps, or there is none, and leaving
    that one robot out of them gives one of at most this many: the robot is left out from the
    first attempt on (``None``: only where nothing trains)."""
    resolver: str | None = None
    """The pretrained joint resolver (:mod:`dcte_sb3.pretrain`) tried on a pair's area before it
    trains: its greedy rollout, kept where it is a valid joint plan (the attempt record's
    ``resolver``; the group's ``solved_by``). ``shipped``: the package's artefact; a path: one
    of ``dcte-pretrain``'s; ``None``: off. It learned from an exhaustive search's plans offline;
    nothing searches at solve time (``resolver_pretrained_on_search_plans``)."""
    fine_tune_steps: int = 0
    """Where the resolver's rollout fails: env steps of DQN from its weights on the area, up to
    its first valid plan, before the attempt trains from scratch (0: none)."""
    resolver_holds_idle_partners: bool = False
    """On each area, the resolver's rollout first holds the group to the current paths of its
    conflict partners that no other group replans this round (those of the round's earlier
    batches among them, ``groups_per_batch``); where that gives no valid plan, they are left out
    as before. The attempt record's ``held_partners``. No search."""
    release_blockers: bool = False
    """Where the resolver's rollout fails on every area, roll it out again with each robot whose
    confirmed path passes through the area left out of the reservations, one at a time; on the
    first area where one gives a valid plan, keep the cheapest and release that robot (the
    group's ``released``): its conflict with the group's plan goes to the next round. No search
    (``robot_released_by_resolver``)."""
    env: Mapping[str, Any] | None = None
    """Joint-env options over the agent's ``env`` and ``joint_env`` sections."""
    model: Mapping[str, Any] | None = None
    """Model arguments over the agent's ``model`` and ``joint_model`` sections."""
    retry_model: Mapping[str, Any] | None = None
    """Model arguments over ``model`` for the attempts after one whose training learned no plan,
    over the agent's ``joint_retry_model`` section (both empty: the same model for every
    attempt); the attempt record has ``retry_model`` (the model arguments that differ from the
    first attempts') where they apply. The joint trainings of those attempts also take the
    agent's ``joint_retry_env`` section over the env options (``retry_env`` in the record)."""

    def __post_init__(self) -> None:
        self._check_counts()
        if self.hold_local_goals not in HELD_EXITS:
            raise ValueError(f"hold_local_goals must be one of {', '.join(HELD_EXITS)}, got {self.hold_local_goals!r}")
        self._check_rewards()
        self._check_reroute()
        if self.retry_model is not None and not isinstance(self.retry_model, Mapping):
            raise ValueError(f"retry_model must be a mapping of model arguments or null, got {self.retry_model!r}")
        if not self.search_areas:
            on = {name: value for name, value in self.search_parts().items() if value not in (None, False, 0)}
            if on:
                parts = sorted({f"pipeline/replan/parts/{SEARCH_PARTS[name]}=off" for name in on})
                raise ValueError(
                    f"search_areas=false: {', '.join(f'{name}={value}' for name, value in on.items())} need(s) the"
                    f" joint search at solve time; turn them off ({' '.join(parts)}) or use pipeline=dcte_unassisted"
                )

    @property
    def waits_on_exits(self) -> bool:
        """Each robot of a window's plan waits on its exit to its end step (``hold_local_goals=all``)."""
        return self.hold_local_goals == "all"

    def search_parts(self) -> dict[str, Any]:
        """The settings of the parts that need the joint search ([search]), by name."""
        return {name: getattr(self, name) for name in SEARCH_PARTS}

    def as_keywords(self) -> dict[str, Any]:
        """The settings as the keyword arguments they were built from."""
        return {field.name: getattr(self, field.name) for field in fields(self)}

    def _check_counts(self) -> None:
        for name, value in (("max_areas", self.max_areas), ("seeds_per_area", self.seeds_per_area)):
            if value < 1:
                raise ValueError(f"{name} must be at least 1, got {value}")
        if self.alone_attempts < 0:
            raise ValueError(f"alone_attempts must be at least 0, got {self.alone_attempts}")
        if self.max_attempts < (0 if self.alone_attempts else 1):
            # with no joint training a group can still be split (alone_attempts), never less
            least = 0 if self.alone_attempts else 1
            raise ValueError(f"max_attempts must be at least {least}, got {self.max_attempts}")
        at_least = (
            ("alone_first_max_steps", self.alone_first_max_steps, 1),
            ("give_up_steps", self.give_up_steps, 1),
            ("max_conflict_steps", self.max_conflict_steps, 0),
            ("blocker_above_steps", self.blocker_above_steps, 0),
            ("patience_above_lowest", self.patience_above_lowest, 0),
        )
        if self.fine_tune_steps < 0 or (self.fine_tune_steps and self.resolver is None):
            raise ValueError(
                f"fine_tune_steps must be at least 0, and 0 without a resolver, got {self.fine_tune_steps}"
            )
        for name in ("release_blockers", "resolver_holds_idle_partners"):
            if getattr(self, name) and self.resolver is None:
                raise ValueError(f"{name} needs a resolver (resolver=shipped or a path)")
        for name, value, least in at_least:
            if value is not None and value < least:
                raise ValueError(f"{name} must be at least {least} or null, got {value}")

    def _check_rewards(self) -> None:
        if self.rested_leave_reward > 0:
            # it would pay a robot on its goal to step off it, where leaving only ever costs the plan
            raise ValueError(f"rested_leave_reward must be at most 0, got {self.rested_leave_reward}")
        if self.rested_return_reward is not None and self.rested_return_reward > 0:
            # stepping aside and back again would pay, a loop the learner could run for ever
            raise ValueError(f"rested_return_reward must be at most 0 or null, got {self.rested_return_reward}")

    def _check_reroute(self) -> None:
        partners = self.reroute_more_partners
        if isinstance(partners, bool) or (partners is not None and partners < 0):
            # a count since a yes/no kept too few or too many ways (benchmarks/notes/)
            raise ValueError(f"reroute_more_partners must be a number of robots (0: none, null: any), got {partners!r}")
        steps = self.reroute_steps_per_partner
        if isinstance(steps, bool) or (steps is not None and steps < 1):
            raise ValueError(
                f"reroute_steps_per_partner must be a number of steps of at least 1 or null, got {steps!r}"
            )


#: every knob's default, for the code that reads settings without building them (the assists)
DEFAULTS: dict[str, Any] = {field.name: field.default for field in fields(JointReplanSettings)}
