"""The physics loop: one pybullet world with the map's boxes and a LIMO per robot, driven step by
step in lockstep through a plan, and followed across calls after an interruption."""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dcte_sb3.plans.plan import Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.stages.execute import Execution, executed_prefix
from dcte_sb3.tracker.lidar import blocked_ways
from dcte_sb3.tracker.limo import Limo
from dcte_sb3.tracker.measurements import TrackMeasurements
from dcte_sb3.tracker.record import TrackRecord
from dcte_sb3.tracker.render import TopDownRenderer
from dcte_sb3.world.grid import Cell
from dcte_sb3.world.scenario import ObstacleEvent

if TYPE_CHECKING:
    from dcte_sb3.tracker.tracker import PybulletTracker

STAGE = "execution"
SIM_TIME_STEP_S = 1 / 240
OBSTACLE_HEIGHT_M = 0.5
SETTLE_S = 0.25


@contextmanager
def quiet_native_output():
    """Silence what pybullet's C code prints on import and connect (build time, ``argv[0]=``),
    which would otherwise land in the middle of a CLI's output."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        os.dup2(devnull.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


class Simulation:
    """One pybullet world with the map's boxes and a LIMO per robot, followed across calls."""

    def __init__(
        self,
        settings: PybulletTracker,
        problem: PlanningProblem,
        starts: tuple[Cell, ...],
        time_offset: int,
        gif_path: Path | None,
    ) -> None:
        with quiet_native_output():
            import pybullet
            from pybullet_utils.bullet_client import BulletClient

            client = BulletClient(connection_mode=pybullet.DIRECT)

        self.settings = settings
        self.cell = float(problem.cell_size_m)
        self.rows, self.cols = problem.grid.shape
        self.goals = problem.goals
        self.t = time_offset
        self.cells = starts
        self._p = client
        self._p.setGravity(0, 0, -9.81)
        self._p.setTimeStep(SIM_TIME_STEP_S)
        # Cone friction off: with it, the anisotropic wheel friction that lets LIMO skid-turn
        # is not applied.
        self._p.setPhysicsEngineParameter(numSolverIterations=settings.solver_iterations, enableConeFriction=0)
        self._plane = self._p.createMultiBody(0, self._p.createCollisionShape(pybullet.GEOM_PLANE))
        half = self.cell / 2
        self._box_shape = self._p.createCollisionShape(
            pybullet.GEOM_BOX, halfExtents=[half, half, OBSTACLE_HEIGHT_M / 2]
        )
        self._box_visual = self._p.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=[half, half, OBSTACLE_HEIGHT_M / 2], rgbaColor=[0.45, 0.45, 0.45, 1]
        )
        self.blocked = problem.grid.copy()
        self._obstacles: dict[int, Cell] = {}
        for cell in zip(*np.nonzero(self.blocked)):
            self._add_box((int(cell[0]), int(cell[1])))
        self.robots = [Limo(self._p, *self.centre(cell)) for cell in starts]
        self._robot_index = {robot.body: i for i, robot in enumerate(self.robots)}
        for _ in range(round(SETTLE_S / SIM_TIME_STEP_S)):
            self._p.stepSimulation()
        self.sim_time_s = 0.0
        self.wall_time_s = 0.0
        self.measurements = TrackMeasurements(starts, self.goals)
        self.failures: list[str] = []
        self.interruptions: list[dict] = []
        self.plan_steps = 0
        self._renderer = (
            None
            if gif_path is None
            else TopDownRenderer(self._p, self.rows, self.cols, self.cell, self.goals, settings.gif_fps, gif_path)
        )
        self._remaining: list[tuple[Cell, ...]] = [() for _ in starts]
        self._final: TrackRecord | None = None

    def centre(self, cell: Cell) -> tuple[float, float]:
        return (cell[1] + 0.5) * self.cell, (self.rows - cell[0] - 0.5) * self.cell

    def _add_box(self, cell: Cell) -> None:
        x, y = self.centre(cell)
        body = self._p.createMultiBody(0, self._box_shape, self._box_visual, basePosition=[x, y, OBSTACLE_HEIGHT_M / 2])
        self._obstacles[body] = cell
        self.blocked[cell] = True

    def follow(
        self, problem: PlanningProblem, plan: Plan, events: Sequence[ObstacleEvent], replan_on_block: bool
    ) -> Execution:
        started = time.perf_counter()
        time_offset = self.t
        pending = [e for e in events if e.t >= time_offset]
        applied: list[ObstacleEvent] = []
        collisions: list[str] = []
        failures_before = len(self.failures)
        interrupted_at = None
        end = plan.horizon
        for k in range(plan.horizon + 1):
            t = time_offset + k
            here = tuple(plan.position(r, k) for r in range(plan.n_robots))
            cells = tuple(
                cell
                for event in pending
                if event.t == t
                for cell in event.cells
                if cell not in here and not self.blocked[cell]
            )
            if cells:
                for cell in cells:
                    self._add_box(cell)
                applied.append(ObstacleEvent(t, cells))
            if k == plan.horizon:
                break
            targets = tuple(plan.position(r, k + 1) for r in range(plan.n_robots))
            self._remaining = [path[k + 1 :] for path in plan.paths]
            blocked = blocked_ways(self._p, self.robots, self._obstacles, self.blocked, self.centre, here, targets)
            if blocked:
                robots = [r + 1 for r, _ in blocked]
                self.interruptions.append(
                    {"t": t, "robots": robots, "detected_by": sorted({how for _, how in blocked})}
                )
                if replan_on_block:
                    interrupted_at = end = k
                else:
                    self.failures += [
                        f"robot {r + 1}: way to {list(targets[r])} blocked at step {t}" for r, _ in blocked
                    ]
                    end = k
                break
            step_failures, step_contacts = self._step(here, targets)
            collisions += step_contacts
            if step_failures:
                self.failures += step_failures
                end = k
                break
            self.t, self.cells = t + 1, targets
            self.plan_steps += 1
        collisions += self.failures[failures_before:]
        executed = Plan(tuple(executed_prefix(path, end) for path in plan.paths))
        reached = tuple(self._at(r, problem.goals[r]) for r in range(plan.n_robots))
        self.wall_time_s += time.perf_counter() - started
        record = self.record()
        report = StageReport(
            STAGE,
            time.perf_counter() - started,
            success=not collisions and (interrupted_at is not None or all(reached)),
            details={
                "executor": self.settings.name,
                "steps": end,
                "interrupted_at": None if interrupted_at is None else time_offset + interrupted_at,
                "collisions": collisions,
                "track": record.to_dict(),
            },
        )
        return Execution(executed, reached, tuple(collisions), tuple(applied), interrupted_at, report)

    def _at(self, robot: int, cell: Cell) -> bool:
        x, y, _ = self.robots[robot].pose()
        return math.dist((x, y), self.centre(cell)) <= self.settings.position_tolerance_m

    def _step(self, here: tuple[Cell, ...], targets: tuple[Cell, ...]) -> tuple[list[str], list[str]]:
        """Drive every robot from ``here`` to ``targets``; returns (failures, new contacts)."""
        settings = self.settings
        substeps = 240 // settings.control_hz
        tick_s = substeps * SIM_TIME_STEP_S
        timeout_s = settings.step_timeout_factor * settings.controller.nominal_step_s(self.cell)
        starts = [self.centre(c) for c in here]
        ends = [self.centre(c) for c in targets]
        moving = [a != b for a, b in zip(here, targets)]
        done = [not m for m in moving]
        contacts = self.measurements.contacts
        contacts_before = len(contacts)
        elapsed = 0.0
        while True:
            positions = []
            for r, robot in enumerate(self.robots):
                x, y, yaw = robot.pose()
                positions.append((x, y))
                self.measurements.cross_track(r, x, y, starts[r], ends[r])
                if not done[r] and math.dist((x, y), ends[r]) <= settings.position_tolerance_m:
                    done[r] = True
                if done[r]:
                    robot.stop()
                else:
                    robot.drive(*settings.controller.command((x, y, yaw), starts[r], ends[r]))
            if all(done):
                break
            if elapsed > timeout_s:
                late = [r for r in range(len(self.robots)) if not done[r]]
                return [
                    f"robot {r + 1} did not reach {list(targets[r])} within {timeout_s:.1f} s at step {self.t + 1}"
                    for r in late
                ], contacts[contacts_before:]
            for _ in range(substeps):
                self._p.stepSimulation()
            elapsed += tick_s
            self.sim_time_s += tick_s
            measured = self.measurements
            measured.count_contacts(
                self._p, self._plane, self._robot_index, self._obstacles, self.sim_time_s, self.t + 1
            )
            measured.closest_approach(self._p, [robot.body for robot in self.robots], positions, self.cell)
            if self._renderer is not None:
                self._renderer.capture_if_due(self.sim_time_s, self.t, self.robots, self._remaining)
        self.measurements.step_finished(targets, moving, self.sim_time_s)
        return [], contacts[contacts_before:]

    def record(self) -> TrackRecord:
        if self._final is not None:
            return self._final
        at_goal = [self._at(r, self.goals[r]) for r in range(len(self.robots))]
        return self.measurements.record(
            at_goal, self.failures, self.interruptions, self.plan_steps, self.sim_time_s, self.wall_time_s
        )

    def close(self) -> None:
        if self._final is not None:
            return
        self._final = self.record()
        if self._renderer is not None:
            self._renderer.save()
        self._p.disconnect()
