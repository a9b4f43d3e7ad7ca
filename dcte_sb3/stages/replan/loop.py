"""Stage 3's loop: the robots of one conflict group replan jointly inside a collision area.

``replan_jointly`` trains a joint-action PERDQN (5 actions per robot, ``5**k`` joint actions) in
a :class:`JointActionGridEnv` cut out of the grid around the cluster's conflicts, from each
robot's cell where the window starts to its cell where it ends, with the confirmed paths of all
other robots as obstacles: as space-time reservations, as the paper's static obstacles (their
cells plus a safety margin), or both. When no joint plan is found, training is retried with a
new seed on a larger area (``seeds_per_area`` tries per area), a bounded number of times, and
with the agent's ``joint_retry_model`` (the tuned preset: twice the gradient steps). When those
are spent, the group splits (``alone_attempts``): one robot replans alone around the others'
paths, where the search finds it a plan.
Before it trains on an area, an exhaustive search over the window's joint states
(:mod:`dcte_sb3.search.joint_states`) says whether any joint plan exists there, and what the cheapest
one costs: an area without one is skipped at once for the next larger one (up to ``max_areas``),
where training on it would spend a whole attempt to learn nothing, and a training stops as soon
as its greedy plan costs no more than the cheapest, since it cannot improve. The search only
decides that; the plan is always the learner's. Each solved greedy plan is judged without the
waits and loops it does not need (dropped wherever the plan stays valid in the area, as stage 4
does to the spliced plan), so a training ends on a plan that stage 4 would have made as cheap as
any. A robot that has rested on its goal before the window and steps off it arrives anew, so
plans are costed with its rest (:func:`rested_on_goal`), and where a plan without such a step is
as cheap as any, the learner is rewarded against it. The conflict partners that no other group
replans in the same round keep their paths; with ``confirm_idle_partners`` a group is held to
them wherever the search finds a joint plan that is, in as few joint steps as without them.
While an attempt trains and one of the run's workers has no job, the next attempt trains
ahead on it, presuming this one learns no plan (:mod:`dcte_sb3.runtime.ahead`): the same
replan as attempts in turn, sooner.
The parts each heuristic adds live in :mod:`dcte_sb3.stages.replan.parts`, the area search in
:mod:`~dcte_sb3.stages.replan.search`, one attempt's training in
:mod:`~dcte_sb3.stages.replan.training`; this module holds the loop and its state.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from typing import Any

from dcte_sb3.plans.plan import CollisionArea, Conflict, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.rl.agent import joint_agent, model_changes
from dcte_sb3.runtime.ahead import settled_in_fork
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.assists import AssistLog, env_assists, search_tag
from dcte_sb3.stages.replan.area import (
    Replan,
    WindowRules,
    collision_area,
    conflict_partners,
    rested_on_goal,
    window_env,
)
from dcte_sb3.stages.replan.attempt import SKIP, Attempt, finish, prepare, training_of
from dcte_sb3.stages.replan.parts.blocker import blocking_robot, unconfirm
from dcte_sb3.stages.replan.settings import DEFAULTS, JointReplanSettings
from dcte_sb3.stages.replan.training import (
    stage_report,
    train_attempt,
)


@settled_in_fork
def replan_jointly(
    problem: PlanningProblem,
    plan: Plan,
    cluster: Sequence[int],
    conflicts: Sequence[Conflict],
    context: RunContext,
    *,
    round_name: str = "stage3",
    replanned: Collection[int] | None = None,
    **knobs: Any,
) -> Replan:
    """Joint PERDQN replanning of ``cluster`` in its collision area; see the module docstring.

    One attempt after another: the schedule (:meth:`GroupReplanning.next_attempt`) picks the area and
    whether the group or one robot alone trains; the hooks before training (:func:`prepare` over
    :func:`~dcte_sb3.stages.replan.attempt.before_training`: the area's search, the parts it
    gates) may skip the area, reroute the group or pick the robot alone; the attempt trains
    (:func:`training_of`, :func:`train_attempt`) and a learned plan ends the replanning
    (:func:`finish`).

    :param knobs: the fields of :class:`~dcte_sb3.stages.replan.settings.JointReplanSettings`,
        where each is documented; a bad value is refused (``ValueError``) before anything trains.
    :param round_name: names the round's trainings (TensorBoard runs, models, seeds).
    :param replanned: the robots that other groups replan this round, from the pipeline
        (``None``: not known, and no partner is held to its path).
    """
    group = GroupReplanning.start(problem, plan, cluster, conflicts, context, round_name, replanned, knobs)
    while group.next_attempt():
        attempt = group.open_attempt()
        prepared = prepare(group, attempt)
        if isinstance(prepared, Replan):
            return prepared
        if prepared is SKIP:
            continue
        group.count_attempt(attempt)
        training = training_of(group, attempt)
        result, fork = train_attempt(training, context)
        replan = finish(group, attempt, training, result, fork)
        if replan is not None:
            return replan
    return Replan(group.last_area(), None, group.report(False))


@dataclass
class GroupReplanning:
    """One group's replanning so far: its settings, the agents its attempts train, the record,
    and where the schedule stands (the area, its seeds, whether the group has split into robots
    alone, and which of the search's parts have had their turn)."""

    problem: PlanningProblem
    plan: Plan
    cluster: tuple[int, ...]
    conflicts: tuple[Conflict, ...]
    context: RunContext
    round_name: str
    settings: JointReplanSettings
    assists: AssistLog
    details: dict[str, Any]
    agent: Any
    options: dict[str, Any]
    retry_agent: Any
    retried: dict[str, Any]
    retried_env: dict[str, Any]
    #: the conflict partners left out of the confirmed paths; ``idle``: those held to theirs
    partners: tuple[int, ...]
    idle: tuple[int, ...]
    started: float
    env_steps: int = 0
    leave_reward_learned_nothing: bool = False
    # trainings so far, none of which has learned a plan (one that does ends the replanning)
    trainings: int = 0
    alone_trainings: int = 0
    area_index: int = 0
    seeds_on_area: int = 0
    splitting: bool = False
    alone_first_tried: bool = False
    reroute_tried: bool = True
    blocker_sought: bool = True
    seek_blocker_first: bool = False
    # the first area's blocking robot, once searched for: the same answer for the fallback
    first_area_blocker: tuple[int, int] | None = None
    first_area_searched: bool = False
    areas: list[CollisionArea] = field(default_factory=list)
    # the sets of partners left out that the resolver has tried its areas with (resolver part)
    resolver_tried: set[tuple[int, ...]] = field(default_factory=set)
    # the partners no other group replans this round, held first by the resolver's rollouts
    resolver_idle: tuple[int, ...] = ()

    @classmethod
    def start(
        cls,
        problem: PlanningProblem,
        plan: Plan,
        cluster: Sequence[int],
        conflicts: Sequence[Conflict],
        context: RunContext,
        round_name: str,
        replanned: Collection[int] | None,
        knobs: dict[str, Any],
    ) -> GroupReplanning:
        """The group before its first attempt: its settings built (a bad knob refused), its
        agents, the partners left out of the confirmed paths and those held to theirs."""
        settings = JointReplanSettings(**knobs)
        assists = AssistLog(stage3_assists(context.agent, **settings.as_keywords()))
        details: dict[str, Any] = {
            "planner": "joint_per_dqn" + ("+resolver" if settings.resolver else "") + search_tag(assists.declared),
            "robots": [robot + 1 for robot in cluster],
            "attempts": [],
        }
        agent, options = joint_agent(context.agent, settings.model, settings.env)
        retry_agent, retry_options = joint_agent(
            context.agent, settings.model, settings.env, retry=True, retry_model=settings.retry_model
        )
        partners = conflict_partners(cluster, conflicts)
        if partners:
            details["unconfirmed"] = [robot + 1 for robot in partners]
        # the partners whose paths stay this round, if they may be held to (see confirm_idle_partners)
        idle: tuple[int, ...] = ()
        if settings.confirm_idle_partners and settings.search_areas and replanned is not None:
            idle = tuple(robot for robot in partners if robot not in set(replanned))
        # the same partners, for the resolver's rollouts to hold to first (no search needed)
        resolver_idle: tuple[int, ...] = ()
        if settings.resolver_holds_idle_partners and replanned is not None:
            resolver_idle = tuple(robot for robot in partners if robot not in set(replanned))
        blocker_sought = not (settings.unconfirm_blocker and settings.search_areas)
        return cls(
            problem, plan, tuple(cluster), tuple(conflicts), context, round_name, settings, assists, details,
            agent, options, retry_agent, model_changes(agent, retry_agent),
            {key: value for key, value in retry_options.items() if options.get(key) != value},
            partners, idle, started=time.perf_counter(),
            reroute_tried=not (settings.reroute_around_rest and settings.search_areas),
            blocker_sought=blocker_sought,
            seek_blocker_first=not blocker_sought and settings.blocker_above_steps is not None,
            resolver_idle=resolver_idle,
        )  # fmt: skip

    def next_attempt(self) -> bool:
        """Whether an attempt follows, on area ``area_index``: the group's joint trainings
        (``max_attempts`` over ``max_areas``), then its robots alone (``alone_attempts``), and
        once both are spent with nothing trained, the same again with the blocking robot left out
        (``unconfirm_blocker``)."""
        settings = self.settings
        while True:
            spent = False
            if not self.splitting and (
                self.trainings >= settings.max_attempts or self.area_index >= settings.max_areas
            ):
                if settings.alone_attempts and len(self.cluster) >= 2:
                    self.splitting, self.area_index, self.seeds_on_area = True, 0, 0  # one robot at a time
                else:
                    spent = True
            if self.splitting and (
                self.alone_trainings >= settings.alone_attempts or self.area_index >= settings.max_areas
            ):
                spent = True
            if not spent:
                return True
            blocker = self._fallback_blocker()
            if blocker is None:
                return False
            self.leave_out(blocker[0])

    def _fallback_blocker(self) -> tuple[int, int] | None:
        """Nothing trained, as the search found no plan anywhere with the others confirmed: the
        robot to leave out of them, once (``None``: none, or sought already)."""
        if self.blocker_sought or self.trainings or self.alone_trainings:
            return None
        self.blocker_sought = True
        if self.first_area_searched:
            return self.first_area_blocker
        return self.blocking_robot(self.area(0))

    def blocking_robot(self, area: CollisionArea) -> tuple[int, int] | None:
        with self.assists.timed("robot_left_out_by_search"):
            return blocking_robot(
                self.problem, self.plan, area, self.options, self.settings.confirmed_paths_as,
                self.settings.safety_margin, self.partners, self.context.deadline,
            )  # fmt: skip

    def leave_out(self, robot: int) -> None:
        """Leave ``robot`` out of the confirmed paths, and start the schedule again."""
        self.partners = unconfirm(self.details, self.partners, robot)
        self.splitting, self.area_index, self.seeds_on_area = False, 0, 0

    def area(self, index: int) -> CollisionArea:
        margin = self.settings.margin + index * self.settings.growth
        return collision_area(
            self.problem, self.plan, self.cluster, self.conflicts, margin, self.settings.max_conflict_steps
        )

    def open_attempt(self) -> Attempt:
        area = self.area(self.area_index)
        self.areas.append(area)
        record: dict[str, Any] = {"rows": list(area.rows), "cols": list(area.cols), "t": [area.t_start, area.t_end]}
        if area.ends:
            record["ends"] = list(area.ends)
        self.details["attempts"].append(record)
        rested = rested_on_goal(self.plan, area)
        if any(rested):
            record["rested"] = list(rested)
        hold = self.settings.hold_local_goals
        area_env = functools.partial(window_env, self.problem, self.plan, area, hold_local_goals=hold)
        return Attempt(len(self.details["attempts"]) - 1, area, record, rested, area_env, self.partners)

    def skip_area(self, attempt: Attempt, why: str) -> object:
        """An area without a joint env or plan is left at once, untrained: it is no attempt, and
        a new seed would not change it."""
        attempt.record["result"] = why
        self.area_index, self.seeds_on_area = self.area_index + 1, 0
        return SKIP

    def count_attempt(self, attempt: Attempt) -> None:
        """An area that trains gets ``seeds_per_area`` attempts; a robot alone first is none of
        them, and the group trains on the same area after it."""
        if not attempt.first_alone:
            self.seeds_on_area += 1
            if self.seeds_on_area == self.settings.seeds_per_area:
                self.area_index, self.seeds_on_area = self.area_index + 1, 0

    @property
    def window_rules(self) -> WindowRules:
        """How the group's window envs are built: its options, the settings' obstacles, and
        its conflict partners left out of the confirmed paths."""
        settings = self.settings
        return WindowRules(
            self.options, settings.confirmed_paths_as, settings.safety_margin, self.partners, settings.hold_local_goals
        )

    def last_area(self) -> CollisionArea:
        return self.areas[-1] if self.areas else self.area(0)

    def report(self, success: bool) -> StageReport:
        return stage_report(self.started, self.env_steps, success, self.details, self.assists)


def stage3_assists(agent: Any, **knobs: Any) -> tuple[str, ...]:
    """What :func:`replan_jointly`'s learners are told besides their rewards with these settings
    (:mod:`dcte_sb3.stages.assists`); a search-assisted one's planner is ``joint_per_dqn+search``.
    ``knobs`` are :class:`JointReplanSettings`' (the defaults for those not given), not checked:
    what a refused combination would declare is still told."""
    knob = DEFAULTS | knobs
    joint, options = joint_agent(agent, knob["model"], knob["env"])
    names = list(env_assists(options))
    stops = joint.early_stopping.patience is not None and knob["stop_at_known_cost"]
    if stops:
        # without the search, or where it is undecided, the known cost is the robots' own shortest paths
        names.append("stop_at_single_robot_lower_bound")
    if knob["search_areas"]:
        switched = (
            ("joint_search_feasibility", True),
            ("stop_at_search_optimum", stops),
            (
                "patience_from_search",
                knob["patience_above_lowest"] is not None and joint.early_stopping.patience is not None,
            ),
            ("exploration_from_search", knob["initial_exploration_per_step"] is not None),
            ("robot_left_out_by_search", knob["unconfirm_blocker"]),
            ("robot_alone_by_search", bool(knob["alone_attempts"]) or knob["alone_first"]),
            ("reroute_gated_by_search", knob["reroute_around_rest"]),
            ("idle_partners_by_search", knob["confirm_idle_partners"]),
        )
        names += [name for name, on in switched if on]
    if knob["resolver"] is not None:
        names += ["resolver_pretrained_on_search_plans", "resolver_actions_checked_one_step_ahead"]
        if knob["release_blockers"]:
            names.append("robot_released_by_resolver")
    if knob["drop_needless_waits"]:
        names.append("waits_dropped_by_plan_check")
    return tuple(names)


def joint_after_a_return(replan: Callable[..., Replan]) -> Callable[..., Replan]:
    """:func:`replan_jointly` for the rounds after one whose plan was an earlier round's (the
    DCTE rounds call it through the ``after_a_return`` attribute): without ``alone_first``, and
    with ``confirm_idle_partners`` where the area search is on (it needs it).

    A robot alone keeps its partner's path, so two partners that cross its route at different
    times can each be given way to in turn, round after round: on room-32-32-4 at 32 robots one
    robot alternated between two plans from round 10 to the last. And a pair that leaves out a
    partner no other group replans meets it again: on maze-32-32-2 and room-32-32-4 at 32
    robots three robots took turns, one pair a round, each ignoring the third, until
    ``max_rounds`` (benchmarks/notes/). Held to that partner's path, where the plan is no longer for
    it, the pair leaves the third no conflict to come back with."""
    keywords = getattr(replan, "keywords", {})
    wanted = {"alone_first": False}
    if keywords.get("search_areas", DEFAULTS["search_areas"]):
        wanted["confirm_idle_partners"] = True
    changes = {key: value for key, value in wanted.items() if keywords.get(key, DEFAULTS[key]) != value}
    return functools.partial(replan, **changes) if changes else replan


# What the DCTE rounds, the reports and the configuration reference ask of a stage-3 function,
# as attributes of it: its assists, its play after a returned plan, and the settings type its
# keywords build (checked when the pipeline is built; documented in docs/configuration.md).
replan_jointly.declared_assists = stage3_assists  # type: ignore[attr-defined]

replan_jointly.after_a_return = joint_after_a_return  # type: ignore[attr-defined]

replan_jointly.settings = JointReplanSettings  # type: ignore[attr-defined]
