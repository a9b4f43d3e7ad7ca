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
(:mod:`dcte_sb3.envs.search`) says whether any joint plan exists there, and what the cheapest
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
ahead on it, presuming this one learns no plan (:mod:`dcte_sb3.pipeline.ahead`): the same
replan as attempts in turn, sooner.
The parts each heuristic adds live in :mod:`dcte_sb3.pipeline.replan.parts`, the area search in
:mod:`~dcte_sb3.pipeline.replan.search`, one attempt's training in
:mod:`~dcte_sb3.pipeline.replan.training`; this module holds the loop and its state.
"""

from __future__ import annotations

import functools
import time
import zlib
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from typing import Any

from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.pipeline.ahead import settled_in_fork
from dcte_sb3.pipeline.assists import AssistLog, env_assists, search_tag
from dcte_sb3.pipeline.individual import robot_seed
from dcte_sb3.pipeline.plan import CollisionArea, Conflict, Plan, StageReport
from dcte_sb3.pipeline.problem import PlanningProblem, RunContext
from dcte_sb3.pipeline.replan.area import Replan, collision_area, conflict_partners, pairs, rested_on_goal, window_env
from dcte_sb3.pipeline.replan.parts.alone import AloneArea, alone_first, robot_alone
from dcte_sb3.pipeline.replan.parts.blocker import blocking_robot, unconfirm
from dcte_sb3.pipeline.replan.parts.idle_partners import hold_idle_partners
from dcte_sb3.pipeline.replan.parts.reroute import reroute_group
from dcte_sb3.pipeline.replan.parts.rests import rest_rewards
from dcte_sb3.pipeline.replan.plan_check import judged
from dcte_sb3.pipeline.replan.search import exploration_from_search, patience_from_search, search_area
from dcte_sb3.pipeline.replan.settings import DEFAULTS, JointReplanSettings
from dcte_sb3.pipeline.replan.training import (
    PRESUMED,
    Training,
    discard_later_attempts,
    record_training_assists,
    stage_report,
    train_attempt,
    with_attempt,
)
from dcte_sb3.rl.agent import joint_agent, model_changes, model_factory
from dcte_sb3.rl.training import TrainingResult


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
    whether the group or one robot alone trains; the area's search and the parts it gates
    (:func:`_prepare`) may skip the area, reroute the group or pick the robot alone; the attempt
    trains (:func:`_training`, :func:`train_attempt`) and a learned plan ends the replanning
    (:func:`_finish`).

    :param knobs: the fields of :class:`~dcte_sb3.pipeline.replan.settings.JointReplanSettings`,
        where each is documented; a bad value is refused (``ValueError``) before anything trains.
    :param round_name: names the round's trainings (TensorBoard runs, models, seeds).
    :param replanned: the robots that other groups replan this round, from the pipeline
        (``None``: not known, and no partner is held to its path).
    """
    group = GroupReplanning.start(problem, plan, cluster, conflicts, context, round_name, replanned, knobs)
    while group.next_attempt():
        attempt = group.open_attempt()
        prepared = _prepare(group, attempt)
        if isinstance(prepared, Replan):
            return prepared
        if prepared is SKIP:
            continue
        group.count_attempt(attempt)
        training = _training(group, attempt)
        result, fork = train_attempt(training, context)
        replan = _finish(group, attempt, training, result, fork)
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
            "planner": "joint_per_dqn" + search_tag(assists.declared),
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
        blocker_sought = not (settings.unconfirm_blocker and settings.search_areas)
        return cls(
            problem, plan, tuple(cluster), tuple(conflicts), context, round_name, settings, assists, details,
            agent, options, retry_agent, model_changes(agent, retry_agent),
            {key: value for key, value in retry_options.items() if options.get(key) != value},
            partners, idle, started=time.perf_counter(),
            reroute_tried=not (settings.reroute_around_rest and settings.search_areas),
            blocker_sought=blocker_sought,
            seek_blocker_first=not blocker_sought and settings.blocker_above_steps is not None,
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
        area_env = functools.partial(window_env, self.problem, self.plan, area)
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

    def last_area(self) -> CollisionArea:
        return self.areas[-1] if self.areas else self.area(0)

    def report(self, success: bool) -> StageReport:
        return stage_report(self.started, self.env_steps, success, self.details, self.assists)


#: what a part gives back for an area it leaves untrained
SKIP = object()


@dataclass
class Attempt:
    """One attempt: its area and record, and what the search and its parts made of the area."""

    index: int
    area: CollisionArea
    record: dict[str, Any]
    rested: tuple[int, ...]
    area_env: functools.partial
    unconfirmed: tuple[int, ...]
    #: the robot that trains alone (the schedule's split, or ``alone_first``)
    alone: AloneArea | None = None
    first_alone: bool = False
    probe: JointActionGridEnv | None = None
    lowest_cost: int | None = None


def _prepare(group: GroupReplanning, attempt: Attempt) -> Replan | object | None:
    """The area's search and the parts it gates, before the attempt trains: ``SKIP`` for an
    area left untrained, a :class:`Replan` where the group was rerouted, else ``None``."""
    if group.splitting:
        # the robots alone are searched instead: the joint search said its piece before
        with group.assists.timed("robot_alone_by_search"):
            attempt.alone = robot_alone(group, attempt)
        if attempt.alone is None:
            return group.skip_area(
                attempt, "no robot of the group has a plan alone in this area (exhaustive search): not trained"
            )
        return None
    skipped = _search_jointly(group, attempt)
    if skipped is not None:
        return skipped
    rerouted = reroute_group(group, attempt)
    if rerouted is not None:
        return rerouted
    alone_first(group, attempt)
    attempt.first_alone = attempt.alone is not None
    return None


def _search_jointly(group: GroupReplanning, attempt: Attempt) -> object | None:
    """The area's joint env and, with ``search_areas``, its exhaustive search: the lowest cost
    a training may stop at, an area with no joint plan skipped, and on the first area a robot
    left out where its path blocks (``blocker_above_steps``). ``SKIP`` or ``None``."""
    settings, record = group.settings, attempt.record
    try:
        attempt.probe = attempt.area_env(
            group.options, settings.confirmed_paths_as, settings.safety_margin, attempt.unconfirmed
        )
    except ValueError as error:
        return group.skip_area(attempt, f"no joint env: {error}")
    # no joint plan costs less than the sum of the robots' own shortest paths
    attempt.lowest_cost = int(attempt.probe.shortest_distances.sum())
    if not settings.search_areas:
        return None
    with group.assists.timed("joint_search_feasibility"):
        attempt.lowest_cost = search_area(
            attempt.probe, record, attempt.lowest_cost, attempt.rested, group.context.deadline
        )
    # a search too large to decide has no fewest_steps, and seeks no blocker
    fewest = record.get("fewest_steps", 0)
    if group.seek_blocker_first and group.area_index == 0 and (fewest is None or fewest > settings.blocker_above_steps):
        group.seek_blocker_first = False
        blocker = group.blocking_robot(attempt.area)
        group.first_area_blocker, group.first_area_searched = blocker, True
        if blocker is not None and blocker[1] <= settings.blocker_above_steps:
            group.blocker_sought = True
            # on the first area, before anything trained: the schedule stands where it is
            group.partners = unconfirm(group.details, group.partners, blocker[0])
            record["result"] = f"not trained: robot {blocker[0] + 1} left out of the confirmed paths"
            return SKIP
    if attempt.lowest_cost is None:
        return group.skip_area(attempt, "no joint plan in this area (exhaustive search): not trained")
    return None


def _training(group: GroupReplanning, attempt: Attempt) -> Training:
    """The attempt's training: its env (the robot alone's, or the group's with its idle partners
    held and its rest rewards), its model (the retry model after a training that learned
    nothing), its exploration and patience from the search, its seed and its stop rules."""
    settings, record, context = group.settings, attempt.record, group.context
    retrying = bool((group.retried or group.retried_env) and group.trainings)
    fewest_steps = record.get("fewest_steps")
    if attempt.alone is not None:
        alone = attempt.alone
        record["alone"] = alone.record
        attempt.area, attempt.probe, attempt.lowest_cost, attempt.rested = (
            alone.area,
            alone.env,
            alone.lowest_cost,
            alone.rested,
        )
        fewest_steps = alone.record["fewest_steps"]
        make_env = alone.make_env
    else:
        make_env = _group_env(group, attempt, fewest_steps, retrying)
    attempt_agent = group.agent
    if retrying:
        attempt_agent = group.retry_agent
        if group.retried:
            record["retry_model"] = group.retried
    make_model = model_factory(attempt_agent)
    eps = exploration_from_search(settings, attempt_agent, fewest_steps, record)
    if eps is not None:
        make_model = functools.partial(make_model, exploration_initial_eps=eps)
        group.assists.use("exploration_from_search")
    patience = patience_from_search(settings, attempt_agent.early_stopping.patience, record)
    if patience is None:
        patience = attempt_agent.early_stopping.patience
    else:
        group.assists.use("patience_from_search")
    area, name = attempt.area, group.round_name
    return Training(
        make_env=make_env,
        make_model=make_model,
        agent=attempt_agent,
        area=area,
        name=f"{name}_robots{'-'.join(str(r + 1) for r in area.robots)}_attempt{attempt.index + 1}",
        # its own seed per round, cluster and attempt: a retry is a new draw
        seed=robot_seed(context.seed, zlib.crc32(f"{name}/{min(group.cluster)}/{attempt.index}".encode())),
        patience=patience,
        lowest_cost=attempt.lowest_cost if settings.stop_at_known_cost else None,
        give_up_after=None if settings.give_up_steps is None else int(settings.give_up_steps) * pairs(area),
        refine=functools.partial(judged, attempt.probe, attempt.rested, settings.drop_needless_waits),
    )


def _group_env(group: GroupReplanning, attempt: Attempt, fewest_steps: int | None, retrying: bool) -> functools.partial:
    """The group's joint env for the attempt: its idle partners held to their paths where the
    search allows (``confirm_idle_partners``), its rest rewards, and the retry env's options."""
    settings, record = group.settings, attempt.record
    held_started = time.perf_counter()
    held = hold_idle_partners(
        attempt.area_env, group.options, settings.confirmed_paths_as, settings.safety_margin, group.idle,
        group.partners, attempt.rested, fewest_steps, group.context.deadline,
    )  # fmt: skip
    if group.idle and fewest_steps is not None:
        group.assists.use("idle_partners_by_search", time.perf_counter() - held_started)
    if held is not None:
        attempt.probe, attempt.unconfirmed, attempt.lowest_cost = held.env, held.unconfirmed, held.lowest_cost
        record |= held.record | {"confirmed_partners": [robot + 1 for robot in group.idle]}
    area_options = group.options | rest_rewards(settings, attempt.rested, record, group.leave_reward_learned_nothing)
    if retrying and group.retried_env:
        area_options = area_options | group.retried_env
        record["retry_env"] = group.retried_env
    return functools.partial(
        attempt.area_env, area_options, settings.confirmed_paths_as, settings.safety_margin, attempt.unconfirmed
    )


def _finish(
    group: GroupReplanning, attempt: Attempt, training: Training, result: TrainingResult, fork: Any
) -> Replan | None:
    """What the attempt's training came to: the group's plan if it learned one, else ``None``
    for the next attempt (or, where a fork went on ahead, the fork's outcome)."""
    record, context = attempt.record, group.context
    if fork is PRESUMED:
        # this process is the fork: on as if the attempt had learned no plan
        group.details.setdefault("trained_ahead", []).append(attempt.index + 1)
        fork = None
    searched = record.get("lowest_cost") is not None or attempt.alone is not None
    record_training_assists(group.assists, result, searched=searched)
    group.env_steps += result.env_steps
    group.trainings += not attempt.first_alone
    group.alone_trainings += group.splitting
    record |= {"env_steps": result.env_steps, "wall_time_s": round(result.wall_time_s, 3)}
    if result.best is None:
        group.leave_reward_learned_nothing |= "leave_goal_rewards" in record
        record["result"] = (
            f"gave up after {result.env_steps} steps without a solved rollout"
            if result.gave_up
            else "no collision-free joint plan learned"
        )
        # what follows this attempt is the fork's to tell: it went on ahead
        outcome = None if fork is None else fork.outcome()
        return None if outcome is None else with_attempt(outcome, attempt.index, record, result.env_steps)
    if fork is not None:
        ran_s = fork.cancel()
        details = group.details
        details["trained_ahead_cancelled_s"] = round(details.get("trained_ahead_cancelled_s", 0.0) + ran_s, 3)
        discard_later_attempts(context, group.round_name, group.cluster, attempt.index)
    record["result"] = f"solved in {result.best.steps} local steps"
    record["cost"] = result.best.cost
    record["first_success_step"] = result.first_success_step
    area = training.area
    segments = tuple(tuple(area.to_global(cell) for cell in result.best.path(k)) for k in range(len(area.robots)))
    return Replan(area, segments, group.report(True))


def stage3_assists(agent: Any, **knobs: Any) -> tuple[str, ...]:
    """What :func:`replan_jointly`'s learners are told besides their rewards with these settings
    (:mod:`dcte_sb3.pipeline.assists`); a search-assisted one's planner is ``joint_per_dqn+search``.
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
