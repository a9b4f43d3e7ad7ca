"""The pybullet tracker: LIMO robots drive the plan step by step, in lockstep, and are measured.

Cell (row, col) has its centre at x = (col + 0.5) * cell, y = (rows - row - 0.5) * cell, so the
map reads as printed when seen from above. Every robot starts facing +x (east). A plan step t -> t+1
begins only when every robot has finished step t: a robot waits where the plan waits, so the
physical run follows the space-time plan that was validated.

New obstacles (stage 6) appear as boxes at the start of their time step, except on cells a robot
stands on. Before each step a robot about to move checks its way: a ray cast toward its next cell
(as its LiDAR would see it) and the map's next cell. If either is blocked the robots stop there and
the executor returns ``interrupted_at``; the pipeline replans from the cells they stand on, and the
next call continues the same simulation, so poses, time and measurements carry over.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.stages.execute import Execution
from dcte_sb3.tracker.controller import WaypointController
from dcte_sb3.tracker.record import TRACK_FILE, RobotTrack, TrackRecord, write_track
from dcte_sb3.tracker.simulation import STAGE, Simulation
from dcte_sb3.world.scenario import ObstacleEvent

__all__ = ["STAGE", "TRACK_FILE", "PybulletTracker", "RobotTrack", "TrackRecord", "track_plan", "write_track"]


@dataclass
class PybulletTracker:
    """Stage-5 executor on pybullet LIMO robots (``tracker=pybullet``).

    :param controller: the (v, omega) law each robot follows its segments with.
    :param control_hz: rate of the (v, omega) commands; the physics runs at 240 Hz.
    :param solver_iterations: pybullet's constraint solver iterations per physics step.
    :param position_tolerance_m: how close to a cell centre a robot must come to finish a step.
    :param step_timeout_factor: a step fails after this many times the nominal step time.
    :param output_dir: where ``track.json`` (and ``track.gif``) go; ``None`` writes nothing.
    :param gif: also render the run with TinyRenderer into ``output_dir/track.gif``.
    :param gif_fps: frames per simulated second in the GIF.
    :param name: the executor's label in ``result.json`` and the reports.
    """

    controller: WaypointController = field(default_factory=WaypointController)
    control_hz: int = 60
    solver_iterations: int = 10
    position_tolerance_m: float = 0.1
    step_timeout_factor: float = 3.0
    output_dir: str | None = None
    gif: bool = False
    gif_fps: float = 2.0
    name: str = "pybullet"
    _simulation: Simulation | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if not 1 <= self.control_hz <= 240 or 240 % self.control_hz:
            raise ValueError(f"tracker control_hz must divide 240, got {self.control_hz}")
        for key in ("solver_iterations", "position_tolerance_m", "step_timeout_factor", "gif_fps"):
            if not getattr(self, key) > 0:
                raise ValueError(f"tracker {key} must be positive, got {getattr(self, key)}")

    def __call__(
        self,
        problem: PlanningProblem,
        plan: Plan,
        events: Sequence[ObstacleEvent],
        time_offset: int = 0,
        replan_on_block: bool = True,
    ) -> Execution:
        """Track ``plan`` from plan time ``time_offset``; a call after an interruption continues
        the running simulation. With ``replan_on_block`` false a blocked robot is a failure
        instead of an interruption (there is no planner to hand back to)."""
        simulation = self._simulation
        starts = tuple(path[0] for path in plan.paths)
        if simulation is None or time_offset == 0 or simulation.t != time_offset or simulation.cells != starts:
            if simulation is not None:
                simulation.close()
            gif_path = Path(self.output_dir) / "track.gif" if self.gif and self.output_dir else None
            simulation = Simulation(self, problem, starts, time_offset, gif_path)
            self._simulation = simulation
        execution = simulation.follow(problem, plan, events, replan_on_block)
        if execution.interrupted_at is None:
            simulation.close()
        if self.output_dir is not None:
            write_track(Path(self.output_dir) / TRACK_FILE, simulation.record())
        return execution

    @property
    def record(self) -> TrackRecord | None:
        """The measurements of the latest run so far."""
        return None if self._simulation is None else self._simulation.record()


def track_plan(
    problem: PlanningProblem,
    plan: Plan,
    events: Sequence[ObstacleEvent] = (),
    tracker: PybulletTracker | None = None,
    gif_path: Path | None = None,
) -> tuple[Execution, TrackRecord]:
    """Track a finished plan once, with no replanning (what ``dcte-track`` does)."""
    tracker = tracker or PybulletTracker()
    simulation = Simulation(tracker, problem, tuple(path[0] for path in plan.paths), 0, gif_path)
    try:
        execution = simulation.follow(problem, plan, events, replan_on_block=False)
    finally:
        simulation.close()
    return execution, simulation.record()
