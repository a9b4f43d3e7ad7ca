"""What every pipeline shares: execution with the new-obstacle loop, validation, the result.

A pipeline subclasses :class:`Pipeline` and implements :meth:`Pipeline.plan`, stages 1 to 4 in
DCTE's terms: a conflict-free plan for the problem. :meth:`Pipeline.run` then executes it (stage 5)
and, when new obstacles block a remaining path, asks :meth:`Pipeline.plan` again from where the
robots stand (stage 6). Nothing is reported as a success unless :func:`plan_faults` finds no
fault in what was executed.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from dcte_sb3.plans.plan import CollisionArea, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.execute import Execution, GridExecutor
from dcte_sb3.world.scenario import ObstacleEvent, Scenario


class PlanningInputError(ValueError):
    """A pipeline cannot take this problem at all (bad input, not a planning failure)."""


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


class Pipeline(ABC):
    """Plan, execute, replan after new obstacles, validate. Subclasses set ``name`` and
    ``max_event_replans`` and implement :meth:`plan`.

    :param name: the pipeline's label in ``result.json``, run directories and reports.
    :param max_event_replans: times new obstacles may send the robots back to planning.
    """

    name: str
    max_event_replans: int

    def declared_assists(self, agent) -> dict[str, tuple[str, ...]]:
        """Per stage, the assists its learners are told with ``agent``
        (:mod:`dcte_sb3.stages.assists`); none for a pipeline that learns nothing."""
        return {}

    @abstractmethod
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
        """A conflict-free plan with new paths for ``robots`` (the others may keep theirs from
        ``keep``), appending a report per stage to ``stages``; or ``None`` and why."""

    def run(
        self,
        scenario: Scenario,
        context: RunContext,
        executor: Callable[..., Execution] | None = None,
        stages: list[StageReport] | None = None,
    ) -> PipelineResult:
        """Plan, execute and validate. Stage reports are appended to ``stages`` as they finish,
        so a caller interrupted half-way still has the finished ones."""
        executor = executor or GridExecutor()
        stages = [] if stages is None else stages
        areas: list[CollisionArea] = []
        problem = PlanningProblem.from_scenario(scenario)
        plan, failure = self.plan(problem, range(problem.n_robots), None, context, stages, areas, "stage1")
        executed: Plan | None = None
        applied: list[ObstacleEvent] = []
        upcoming = list(scenario.events)
        offset = 0
        replans = 0
        # Contacts of every execution segment count, also those before a stage-6 interruption:
        # the next segment starts a fresh list, and the grid validator never sees physical contacts.
        collisions: list[str] = []
        while plan is not None:
            context.check_deadline("execution")
            execution = executor(problem, plan, upcoming, offset)
            stages.append(execution.report)
            applied += execution.applied_events
            collisions += execution.collisions
            executed = execution.executed if executed is None else _concatenate(executed, execution.executed)
            if execution.interrupted_at is None:
                if collisions or not all(execution.reached_goal):
                    failure = "execution failed: " + "; ".join(collisions or ("a robot missed its goal",))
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
            grid = problem.grid.copy()
            for event in execution.applied_events:
                grid[tuple(zip(*event.cells))] = True
            here = tuple(plan.position(robot, step) for robot in range(plan.n_robots))
            problem = PlanningProblem(grid, here, problem.goals, problem.cell_size_m, base_grid=problem.map_grid)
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


def _concatenate(first: Plan, second: Plan) -> Plan:
    """``second`` continues ``first``: it starts where ``first`` ends, so that cell is not repeated."""
    return Plan(tuple(a + b[1:] for a, b in zip(first.paths, second.paths)))
