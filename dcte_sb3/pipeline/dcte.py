"""The DCTE pipeline end to end: stages 1 to 6 over swappable stage callables.

1. ``plan_individually(problem, robots, context, round_name=...)`` -> :class:`IndividualPaths`
2. :func:`detect_conflicts` and :func:`cluster_conflicts` (central, not swappable: they are exact)
3. ``replan(problem, plan, cluster, conflicts, context, round_name=...)`` -> :class:`Replan`
4. :func:`splice_paths` and :func:`remove_needless_waits`, then back to 2, for ``max_rounds``
5. ``executor(problem, plan, events, time_offset)`` -> :class:`Execution`
6. when new obstacles block a remaining path, the affected robots go back to stage 1 from where
   they stand, the others keep their remaining paths, and execution resumes.

Nothing is reported as a success unless :func:`plan_faults` finds no fault in what was executed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from dcte_sb3.pipeline.conflicts import cluster_conflicts, detect_conflicts
from dcte_sb3.pipeline.execute import Execution, GridExecutor
from dcte_sb3.pipeline.individual import IndividualPaths
from dcte_sb3.pipeline.plan import CollisionArea, Plan, StageReport
from dcte_sb3.pipeline.problem import PlanningProblem, RunContext
from dcte_sb3.pipeline.replan import Replan
from dcte_sb3.pipeline.splice import remove_needless_waits, splice_paths
from dcte_sb3.pipeline.validate import plan_faults
from dcte_sb3.world.scenario import ObstacleEvent, Scenario


@dataclass
class PipelineResult:
    """What a pipeline run produced; ``plan`` is what the robots executed, from their starts."""

    success: bool
    plan: Plan | None
    stages: list[StageReport]
    areas: list[CollisionArea] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)
    failure: str | None = None
    applied_events: tuple[ObstacleEvent, ...] = ()
    replans_after_events: int = 0

    @property
    def env_steps(self) -> int:
        return sum(stage.env_steps for stage in self.stages)


@dataclass
class DCTEPipeline:
    """Hybrid decentralized and centralized training and execution, stage by stage.

    :param plan_individually: stage 1 callable (``learn_individual_paths`` or ``astar_individual_paths``).
    :param replan: stage 3 callable (``replan_jointly`` or ``replan_prioritized``).
    :param max_rounds: rounds of conflict detection and replanning before giving up.
    :param max_event_replans: times new obstacles may send the robots back to planning.
    """

    plan_individually: Callable[..., IndividualPaths]
    replan: Callable[..., Replan]
    max_rounds: int = 5
    max_event_replans: int = 5
    name: str = "dcte"

    def run(
        self, scenario: Scenario, context: RunContext, executor: Callable[..., Execution] | None = None
    ) -> PipelineResult:
        executor = executor or GridExecutor()
        stages: list[StageReport] = []
        areas: list[CollisionArea] = []
        problem = PlanningProblem.from_scenario(scenario)
        plan, failure = self.plan(problem, range(problem.n_robots), None, context, stages, areas, "stage1")
        executed: Plan | None = None
        applied: list[ObstacleEvent] = []
        upcoming = list(scenario.events)
        offset = 0
        replans = 0
        while plan is not None:
            execution = executor(problem, plan, upcoming, offset)
            stages.append(execution.report)
            applied += execution.applied_events
            executed = execution.executed if executed is None else _concatenate(executed, execution.executed)
            if execution.interrupted_at is None:
                if not execution.success:
                    failure = "execution failed: " + "; ".join(execution.collisions or ("a robot missed its goal",))
                break
            if replans == self.max_event_replans:
                failure = (
                    f"new obstacles interrupted execution more than max_event_replans={self.max_event_replans} times"
                )
                plan = None
                break
            replans += 1
            step = execution.interrupted_at
            offset += step
            upcoming = [event for event in upcoming if event.t > offset]
            for event in execution.applied_events:
                grid = problem.grid.copy()
                grid[tuple(zip(*event.cells))] = True
                problem = PlanningProblem(grid, problem.starts, problem.goals)
            here = tuple(plan.position(robot, step) for robot in range(plan.n_robots))
            problem = PlanningProblem(problem.grid, here, problem.goals)
            remaining = Plan(tuple(path[step:] or (path[-1],) for path in plan.paths))
            affected = [r for r in range(remaining.n_robots) if any(problem.grid[c] for c in remaining.paths[r])]
            plan, failure = self.plan(problem, affected, remaining, context, stages, areas, f"event{replans}_stage1")
        if plan is None or executed is None:
            return PipelineResult(False, executed, stages, areas, [], failure, tuple(applied), replans)
        executed = executed.trimmed()
        faults = plan_faults(scenario, executed, applied)
        if faults:
            failure = failure or "the validator rejected the executed plan"
        return PipelineResult(
            success=failure is None and not faults,
            plan=executed,
            stages=stages,
            areas=areas,
            faults=faults,
            failure=failure,
            applied_events=tuple(applied),
            replans_after_events=replans,
        )

    def plan(
        self,
        problem: PlanningProblem,
        robots,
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
        for round_number in range(1, self.max_rounds + 1):
            started = time.perf_counter()
            conflicts = detect_conflicts(plan)
            clusters = cluster_conflicts(conflicts)
            stages.append(
                StageReport(
                    "conflict_detection",
                    time.perf_counter() - started,
                    details={
                        "round": round_number,
                        "conflicts": len(conflicts),
                        "clusters": [[robot + 1 for robot in cluster] for cluster in clusters],
                    },
                )
            )
            if not conflicts:
                return plan, None
            for cluster in clusters:
                replan = self.replan(
                    problem, plan, cluster, conflicts, context, round_name=f"{prefix}stage3_round{round_number}"
                )
                stages.append(replan.report)
                areas.append(replan.area)
                if replan.segments is None:
                    robots_text = ", ".join(str(robot + 1) for robot in cluster)
                    return None, f"stage 3 found no joint plan for robots {robots_text} in round {round_number}"
                area = replan.area
                plan = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments)
            started = time.perf_counter()
            before = plan.sum_of_costs
            plan = remove_needless_waits(plan)
            stages.append(
                StageReport(
                    "path_connection",
                    time.perf_counter() - started,
                    details={"round": round_number, "sum_of_costs_before": before, "sum_of_costs": plan.sum_of_costs},
                )
            )
        if detect_conflicts(plan):
            return None, f"conflicts remain after max_rounds={self.max_rounds}"
        return plan, None


def _concatenate(first: Plan, second: Plan) -> Plan:
    """``second`` continues ``first``: it starts where ``first`` ends, so that cell is not repeated."""
    return Plan(tuple(a + b[1:] for a, b in zip(first.paths, second.paths)))
