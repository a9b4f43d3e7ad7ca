"""The DCTE pipeline end to end: stages 1 to 6 over swappable stage callables.

1. ``plan_individually(problem, robots, context, round_name=...)`` -> :class:`IndividualPaths`
2. :func:`detect_conflicts`, :func:`cluster_conflicts` and :func:`split_cluster` (central, not
   swappable: they are exact) into groups of at most ``max_robots`` robots
3. ``replan(problem, plan, group, conflicts, context, round_name=..., replanned=...)`` ->
   :class:`Replan`, the groups of a round side by side in the run's workers (``replanned``: the
   robots the round's other groups replan), in batches of ``groups_per_batch`` whose plans are
   spliced in before the next batch replans
4. :func:`splice_paths` and :func:`remove_needless_waits`, then back to 2, for ``max_rounds``;
   a round whose plan is one of an earlier round's (``returned_to_round`` in its
   ``path_connection`` report) gives the rounds after it the stage 3 its ``after_a_return``
   makes (:func:`_after_a_return`; for ``replan_jointly``, ``alone_first`` off and, with its area
   search, ``confirm_idle_partners`` on); with ``recurring_groups``
   (:class:`~dcte_sb3.pipeline.recurring.RecurringGroups`), a pair that comes back within a few
   rounds is replanned with the robots it went round with
5. and 6. are :class:`~dcte_sb3.pipeline.base.Pipeline`'s: the executor runs the plan, and when
   new obstacles block a remaining path the affected robots go back to stage 1 from where they
   stand while the others keep their remaining paths.
"""

from __future__ import annotations

import functools
import inspect
import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, replace

from omegaconf import OmegaConf

from dcte_sb3.pipeline.base import Pipeline
from dcte_sb3.pipeline.recurring import RecurringGroups
from dcte_sb3.plans.conflicts import cluster_conflicts, detect_conflicts, split_cluster
from dcte_sb3.plans.plan import CollisionArea, Conflict, Path, Plan, StageReport, as_path
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import remove_needless_waits, splice_paths
from dcte_sb3.runtime.cache import (
    decode_area,
    decode_path,
    decode_report,
    describe_callable,
    encode_area,
    encode_path,
    encode_report,
    input_digest,
)
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.runtime.workers import worker_node
from dcte_sb3.stages.assists import declared_assists
from dcte_sb3.stages.individual import IndividualPaths
from dcte_sb3.stages.replan import Replan


@dataclass
class DCTEPipeline(Pipeline):
    """Hybrid decentralized and centralized training and execution, stage by stage.

    :param plan_individually: stage 1 callable (``learn_individual_paths`` or ``astar_individual_paths``).
    :param replan: stage 3 callable (``replan_jointly`` or ``replan_prioritized``).
    :param max_rounds: rounds of conflict detection and replanning before giving up.
    :param max_robots: most robots replanned jointly (``5**max_robots`` joint actions): each
        round splits every cluster into disjoint groups of at most this many robots from its
        conflicts in time order (:func:`split_cluster`), which replan side by side.
    :param max_event_replans: times new obstacles may send the robots back to planning.
    :param groups_per_batch: a round's groups replan in batches of this many, side by side; each
        batch's plans are spliced in before the next batch replans, whose groups then hold to
        them like any confirmed path (``None``: all of a round's groups at once). Groups that
        replan side by side know nothing of each other's new paths, and on maze-32-32-2 at 32
        robots two thirds of a round's groups were robots that two groups of the round before
        had replanned (benchmarks/notes/). The batches, not the workers, decide what each group sees,
        so a run's result does not depend on ``n_jobs``.
    :param recurring_groups: grows a group that came back within a few rounds with the robots
        it went round with (:mod:`dcte_sb3.pipeline.recurring`; ``None``: groups as split).
    """

    plan_individually: Callable[..., IndividualPaths]
    replan: Callable[..., Replan]
    max_rounds: int = 30
    max_robots: int = 2
    max_event_replans: int = 5
    groups_per_batch: int | None = None
    recurring_groups: RecurringGroups | None = None
    name: str = "dcte"

    def __post_init__(self) -> None:
        if self.max_robots < 2:
            raise ValueError(
                f"max_robots must be at least 2 (a joint replanning needs two robots), got {self.max_robots}"
            )
        if self.groups_per_batch is not None and (
            isinstance(self.groups_per_batch, bool)
            or not isinstance(self.groups_per_batch, int)
            or self.groups_per_batch < 1
        ):
            raise ValueError(
                f"groups_per_batch must be a positive number of groups or null, got {self.groups_per_batch!r}"
            )
        for stage, callable_ in (("plan_individually", self.plan_individually), ("replan", self.replan)):
            _check_keywords(stage, callable_)

    def declared_assists(self, agent) -> dict[str, tuple[str, ...]]:
        return {
            "decentralized_planning": declared_assists(self.plan_individually, agent),
            "joint_replanning": declared_assists(self.replan, agent),
        }

    def plan(
        self,
        problem: PlanningProblem,
        robots: Sequence[int],
        keep: Plan | None,
        context: RunContext,
        stages: list[StageReport],
        areas: list[CollisionArea],
        round_name: str,
    ) -> tuple[Plan | None, str | None]:
        """Stages 1 to 4: new paths for ``robots`` (the others keep theirs from ``keep``)."""
        robots = list(robots)
        individual = self.plan_individually(problem, robots, context, round_name=round_name)
        stages.append(individual.report)
        if individual.failed:
            failed = ", ".join(str(robot + 1) for robot in individual.failed)
            return None, f"stage 1 found no path for robot(s) {failed}"
        paths = [individual.paths[r] if r in individual.paths else keep.paths[r] for r in range(problem.n_robots)]
        plan = Plan(tuple(paths))
        prefix = round_name.removesuffix("stage1")
        stage3 = self.replan
        rounds_of_plans: dict[tuple[Path, ...], int] = {}
        recurring = None if self.recurring_groups is None else replace(self.recurring_groups, rounds=[])
        for round_number in range(1, self.max_rounds + 1):
            started = time.perf_counter()
            conflicts = detect_conflicts(plan)
            clusters = cluster_conflicts(conflicts)
            groups = [group for cluster in clusters for group in split_cluster(cluster, conflicts, self.max_robots)]
            details = {
                "round": round_number,
                "conflicts": len(conflicts),
                "clusters": [[robot + 1 for robot in cluster] for cluster in clusters],
            }
            if recurring is not None:
                groups, grown = recurring.regroup(groups)
                if grown:
                    details["grown_groups"] = grown
            details["groups"] = [[robot + 1 for robot in group] for group in groups]
            stages.append(StageReport("conflict_detection", time.perf_counter() - started, details=details))
            if not conflicts:
                return plan, None
            name = f"{prefix}stage3_round{round_number}"
            failed = []
            batch = len(groups) if self.groups_per_batch is None else self.groups_per_batch
            for first in range(0, len(groups), batch):
                context.check_deadline(name)
                if first:
                    conflicts = detect_conflicts(plan)  # with the earlier batches' plans spliced in
                later = {robot for group in groups[first + batch :] for robot in group}
                replans = self._replan_groups(
                    stage3, problem, plan, groups[first : first + batch], conflicts, context, name, later
                )
                for group, replan in zip(groups[first : first + batch], replans):
                    stages.append(replan.report)
                    areas.append(replan.area)
                    if replan.segments is None:
                        failed.append(group)
                        continue
                    area = replan.area
                    plan = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
            if len(failed) == len(groups):
                # Nothing changed, so another round would pose the same problems again. The
                # round's plan goes on its record: the run has no other, and what its windows
                # hold can then be searched offline.
                details["unresolved_paths"] = plan.to_lists()
                robots_text = "; ".join(", ".join(str(robot + 1) for robot in group) for group in failed)
                return None, f"stage 3 found no joint plan for robots {robots_text} in round {round_number}"
            started = time.perf_counter()
            before = plan.sum_of_costs
            plan = remove_needless_waits(plan)
            details = {"round": round_number, "sum_of_costs_before": before, "sum_of_costs": plan.sum_of_costs}
            earlier = rounds_of_plans.setdefault(tuple(as_path(path) for path in plan.paths), round_number)
            if earlier != round_number:
                details["returned_to_round"] = earlier
                stage3 = _after_a_return(stage3)
            stages.append(StageReport("path_connection", time.perf_counter() - started, details=details))
        if detect_conflicts(plan):
            details["unresolved_paths"] = plan.to_lists()  # the last path connection's
            return None, f"conflicts remain after max_rounds={self.max_rounds}"
        return plan, None

    def _replan_groups(
        self,
        replan: Callable[..., Replan],
        problem: PlanningProblem,
        plan: Plan,
        groups: Sequence[Sequence[int]],
        conflicts: Sequence[Conflict],
        context: RunContext,
        round_name: str,
        replanned_later: Collection[int] = (),
    ) -> list[Replan]:
        """Stage 3 for every group of a batch, in the run's workers (``context.workers``).

        Every group replans against the same plan, whatever the order or the number of
        workers, so the result does not depend on the workers; conflicts between the new
        segments of two groups are the next batch's or round's. ``replanned_later``: the robots
        that the round's later batches replan. Finished groups are read from the run's cache
        when a resumed run has done them.
        """
        in_groups = {robot for group in groups for robot in group} | set(replanned_later)
        jobs = [
            _GroupJob(
                index,
                replan,
                problem,
                plan,
                tuple(group),
                tuple(conflicts),
                round_name,
                tuple(sorted(in_groups - set(group))),
            )
            for index, group in enumerate(groups)
        ]
        keys = [self._cache_key(job, context) for job in jobs]
        replans: dict[int, Replan] = {}
        for job, key in zip(jobs, keys):
            entry = None if context.cache is None else context.cache.load(key)
            if entry is not None:
                replans[job.index] = _decode_replan(entry)
        pending = [job for job in jobs if job.index not in replans]
        # Workers write no cache (this process does, as results come in) and show no progress bars.
        in_process = context.workers.runs_in_process
        worker_context = replace(context, cache=None, progress_bar=context.progress_bar and in_process)

        def finished(job: _GroupJob, replan: Replan) -> None:
            replans[job.index] = replan
            if context.cache is not None:
                context.cache.store(keys[job.index], _encode_replan(replan))

        context.workers.run(functools.partial(_replan_group, worker_context), pending, finished, context.run_dir)
        return [replans[job.index] for job in jobs]

    def _cache_key(self, job: _GroupJob, context: RunContext) -> str:
        agent = OmegaConf.to_container(context.agent) if context.agent is not None else None
        settings = (describe_callable(job.replan), agent, context.seed)
        digest = input_digest(job.problem.grid, job.plan.paths, job.group, job.replanned, *settings)
        return f"{job.round_name}_robots{'-'.join(str(robot + 1) for robot in job.group)}_{digest}"


def _check_keywords(stage: str, callable_: Callable) -> None:
    """Refuse a stage's settings that its function does not take (a preset's setting left over
    after the stage was swapped, say), when the pipeline is built instead of in a worker.

    A function whose keywords build a settings dataclass (``**knobs``) names it in a ``settings``
    attribute, as :func:`~dcte_sb3.stages.replan.replan_jointly` does, and the settings are
    built here: ``TypeError`` for a knob they do not have, their own ``ValueError`` for a bad
    value."""
    func = getattr(callable_, "func", None)
    if func is None:
        return
    check = getattr(func, "settings", None) or inspect.signature(func).bind_partial
    try:
        check(**callable_.keywords)
    except TypeError as error:
        raise ValueError(f"pipeline.{stage}: {getattr(func, '__name__', func)}: {error}") from None


def _after_a_return(replan: Callable[..., Replan]) -> Callable[..., Replan]:
    """``replan`` for the rounds after one whose plan was an earlier round's.

    A stage-3 function that plays differently once the rounds go round in a circle says how with
    an ``after_a_return(replan)`` attribute (as it declares its assists with
    ``declared_assists``), so that the rounds name no stage 3; any other stage 3 stays as it is.
    :func:`~dcte_sb3.stages.replan.replan_jointly`'s turns ``alone_first`` off and
    ``confirm_idle_partners`` on."""
    adapt = getattr(getattr(replan, "func", replan), "after_a_return", None)
    return replan if adapt is None else adapt(replan)


@dataclass(frozen=True)
class _GroupJob:
    index: int
    replan: Callable[..., Replan]
    problem: PlanningProblem
    plan: Plan
    group: tuple[int, ...]
    conflicts: tuple[Conflict, ...]
    round_name: str
    replanned: tuple[int, ...]


def _replan_group(context: RunContext, job: _GroupJob) -> Replan:
    replan = job.replan(
        job.problem, job.plan, job.group, job.conflicts, context, round_name=job.round_name, replanned=job.replanned
    )
    node = worker_node()
    if node is not None:  # a Ray actor's: the report says where the group replanned
        replan.report.details["node"] = node
    return replan


def _encode_replan(replan: Replan) -> dict:
    segments = None if replan.segments is None else [encode_path(segment) for segment in replan.segments]
    return {"area": encode_area(replan.area), "segments": segments, "report": encode_report(replan.report)}


def _decode_replan(entry: dict) -> Replan:
    segments = None if entry["segments"] is None else tuple(decode_path(s) for s in entry["segments"])
    return Replan(decode_area(entry["area"]), segments, decode_report(entry["report"]))
