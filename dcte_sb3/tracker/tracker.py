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

import json
import math
import os
import sys
import time
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from dcte_sb3.pipeline.execute import Execution, executed_prefix
from dcte_sb3.pipeline.plan import Plan, StageReport
from dcte_sb3.pipeline.problem import PlanningProblem
from dcte_sb3.tracker.controller import WaypointController
from dcte_sb3.tracker.limo import BODY_RADIUS_M, Limo
from dcte_sb3.world.grid import Cell
from dcte_sb3.world.scenario import ObstacleEvent

STAGE = "execution"
TRACK_FILE = "track.json"
SIM_TIME_STEP_S = 1 / 240
OBSTACLE_HEIGHT_M = 0.5
LIDAR_HEIGHT_M = 0.15
LIDAR_OFFSET_M = BODY_RADIUS_M + 0.02
# how far a robot can move in one control tick, at most (positions are read before the tick)
POSITION_SLACK_M = 0.05
SETTLE_S = 0.25
GIF_SIZE_PX, GIF_FOV_DEG = 320, 40
GIF_COLOURS = [(214, 39, 40), (31, 119, 180), (44, 160, 44), (255, 127, 14), (148, 103, 189), (140, 86, 75)]


@dataclass(frozen=True)
class RobotTrack:
    """How one robot tracked its path (robots are numbered from 1, as in messages)."""

    robot: int
    reached_goal: bool
    time_to_goal_s: float | None
    max_cross_track_error_m: float
    rms_cross_track_error_m: float


@dataclass(frozen=True)
class TrackRecord:
    """What ``track.json`` holds: per robot, and over the whole run."""

    robots: list[RobotTrack]
    min_robot_distance_m: float | None
    robot_robot_contacts: int
    robot_obstacle_contacts: int
    contacts: list[str]
    failures: list[str]
    interruptions: list[dict]
    plan_steps: int
    sim_time_s: float
    wall_time_s: float

    @property
    def success(self) -> bool:
        return all(r.reached_goal for r in self.robots) and not self.contacts and not self.failures

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def to_dict(self) -> dict:
        return {
            "success": self.success,
            **asdict(self),
            "real_time_factor": round(self.real_time_factor, 2),
        }


@contextmanager
def _quiet_native_output():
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


def write_track(path: Path, record: TrackRecord) -> Path:
    """Write ``track.json`` atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(path.suffix + ".partial")
    partial.write_text(json.dumps(record.to_dict(), indent=2) + "\n")
    os.replace(partial, path)
    return path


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
    _simulation: _Simulation | None = field(default=None, init=False, repr=False)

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
            simulation = _Simulation(self, problem, starts, time_offset, gif_path)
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
    simulation = _Simulation(tracker, problem, tuple(path[0] for path in plan.paths), 0, gif_path)
    try:
        execution = simulation.follow(problem, plan, events, replan_on_block=False)
    finally:
        simulation.close()
    return execution, simulation.record()


class _Simulation:
    """One pybullet world with the map's boxes and a LIMO per robot, followed across calls."""

    def __init__(
        self,
        settings: PybulletTracker,
        problem: PlanningProblem,
        starts: tuple[Cell, ...],
        time_offset: int,
        gif_path: Path | None,
    ) -> None:
        with _quiet_native_output():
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
        n = len(self.robots)
        self.sim_time_s = 0.0
        self.wall_time_s = 0.0
        self._cte_max = [0.0] * n
        self._cte_sq = [0.0] * n
        self._cte_samples = [0] * n
        self._goal_time: list[float | None] = [0.0 if c == g else None for c, g in zip(starts, self.goals)]
        self._min_distance: float | None = None
        self._touching: set[tuple[int, int]] = set()
        self.robot_robot_contacts = 0
        self.robot_obstacle_contacts = 0
        self.contacts: list[str] = []
        self.failures: list[str] = []
        self.interruptions: list[dict] = []
        self.plan_steps = 0
        self._gif_path = gif_path
        self._remaining: list[tuple[Cell, ...]] = [() for _ in starts]
        self._frames: list = []
        self._next_frame_s = 0.0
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
            blocked = self._blocked_ways(here, targets)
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

    def _blocked_ways(self, here: tuple[Cell, ...], targets: tuple[Cell, ...]) -> list[tuple[int, str]]:
        """Robots about to move whose next cell is blocked, and what saw it (lidar or map)."""
        found = []
        for r, (cell, target) in enumerate(zip(here, targets)):
            if cell == target:
                continue
            x, y, _ = self.robots[r].pose()
            tx, ty = self.centre(target)
            # The LIMO LiDAR scans all round; the beam toward the next cell starts just outside
            # the robot's own body, which a ray from inside would hit first.
            distance = math.hypot(tx - x, ty - y)
            lead = min(1.0, LIDAR_OFFSET_M / distance) if distance > 0 else 0.0
            origin = [x + (tx - x) * lead, y + (ty - y) * lead, LIDAR_HEIGHT_M]
            hit = self._p.rayTest(origin, [tx, ty, LIDAR_HEIGHT_M])[0][0]
            if hit in self._obstacles:
                found.append((r, "lidar"))
            elif self.blocked[target]:
                found.append((r, "map"))
        return found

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
        contacts_before = len(self.contacts)
        elapsed = 0.0
        while True:
            positions = []
            for r, robot in enumerate(self.robots):
                x, y, yaw = robot.pose()
                positions.append((x, y))
                self._cross_track(r, x, y, starts[r], ends[r])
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
                ], self.contacts[contacts_before:]
            for _ in range(substeps):
                self._p.stepSimulation()
            elapsed += tick_s
            self.sim_time_s += tick_s
            self._measure(positions)
        for r, target in enumerate(targets):
            if target == self.goals[r]:
                if moving[r] or self._goal_time[r] is None:
                    self._goal_time[r] = self.sim_time_s
            else:
                self._goal_time[r] = None
        return [], self.contacts[contacts_before:]

    def _cross_track(self, robot: int, x: float, y: float, start, end) -> None:
        """Distance from the robot to its current segment (its cell centre while it waits)."""
        (ax, ay), (bx, by) = start, end
        dx, dy = bx - ax, by - ay
        length_sq = dx * dx + dy * dy
        s = 0.0 if length_sq == 0 else min(1.0, max(0.0, ((x - ax) * dx + (y - ay) * dy) / length_sq))
        error = math.hypot(x - (ax + s * dx), y - (ay + s * dy))
        self._cte_max[robot] = max(self._cte_max[robot], error)
        self._cte_sq[robot] += error * error
        self._cte_samples[robot] += 1

    def _measure(self, positions: list[tuple[float, float]]) -> None:
        """Contacts (counted once per touch), the closest robot-robot distance, GIF frames."""
        touching = set()
        for point in self._p.getContactPoints():
            a, b = point[1], point[2]
            if self._plane in (a, b):
                continue
            touching.add((min(a, b), max(a, b)))
        for pair in touching - self._touching:
            a, b = pair
            if a in self._robot_index and b in self._robot_index:
                self.robot_robot_contacts += 1
                i, j = sorted((self._robot_index[a] + 1, self._robot_index[b] + 1))
                self.contacts.append(f"robots {i} and {j} touched at {self.sim_time_s:.2f} s (step {self.t + 1})")
            else:
                robot, box = (a, b) if a in self._robot_index else (b, a)
                self.robot_obstacle_contacts += 1
                self.contacts.append(
                    f"robot {self._robot_index[robot] + 1} touched obstacle {list(self._obstacles[box])} "
                    f"at {self.sim_time_s:.2f} s (step {self.t + 1})"
                )
        self._touching = touching
        # Two bodies are at least their centre distance minus both footprint radii apart, so a
        # pair that cannot beat the closest approach so far is not asked for its closest points.
        reach = 2 * self.cell if self._min_distance is None else self._min_distance
        for i in range(len(self.robots)):
            for j in range(i + 1, len(self.robots)):
                if math.dist(positions[i], positions[j]) - 2 * BODY_RADIUS_M - POSITION_SLACK_M > reach:
                    continue
                points = self._p.getClosestPoints(self.robots[i].body, self.robots[j].body, 2 * self.cell)
                if points:
                    distance = max(0.0, min(point[8] for point in points))
                    self._min_distance = distance if self._min_distance is None else min(self._min_distance, distance)
        if self._gif_path is not None and self.sim_time_s >= self._next_frame_s:
            self._frames.append(self._render())
            self._next_frame_s += 1 / self.settings.gif_fps

    def _render(self):
        """A top-down TinyRenderer frame; robots are too small to see at map scale, so each gets
        a numbered disc drawn over its true position, with the rest of its plan as a line and a
        ring on its goal."""
        from PIL import Image, ImageDraw

        size = GIF_SIZE_PX
        half_extent = max(self.rows, self.cols) * self.cell / 2 * 1.05
        cx, cy = self.cols * self.cell / 2, self.rows * self.cell / 2
        height = half_extent / math.tan(math.radians(GIF_FOV_DEG / 2))
        view = self._p.computeViewMatrix([cx, cy, height], [cx, cy, 0], [0, 1, 0])
        projection = self._p.computeProjectionMatrixFOV(GIF_FOV_DEG, 1.0, height / 2, height * 2)
        _, _, rgba, _, _ = self._p.getCameraImage(size, size, view, projection, renderer=self._p.ER_TINY_RENDERER)
        image = Image.fromarray(np.asarray(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3])
        draw = ImageDraw.Draw(image)
        scale = size / (2 * half_extent)
        radius = max(4, round(0.3 * self.cell * scale))

        def pixel(x: float, y: float) -> tuple[float, float]:
            return size / 2 + (x - cx) * scale, size / 2 - (y - cy) * scale

        colours = [GIF_COLOURS[r % len(GIF_COLOURS)] for r in range(len(self.robots))]
        here = [pixel(*robot.pose()[:2]) for robot in self.robots]
        for colour, (px, py), path, goal in zip(colours, here, self._remaining, self.goals):
            draw.line([(px, py)] + [pixel(*self.centre(cell)) for cell in path], fill=colour, width=2)
            gx, gy = pixel(*self.centre(goal))
            draw.ellipse([gx - radius, gy - radius, gx + radius, gy + radius], outline=colour, width=2)
        for number, (colour, (px, py)) in enumerate(zip(colours, here), start=1):
            draw.ellipse([px - radius, py - radius, px + radius, py + radius], fill=colour, outline=(0, 0, 0))
            draw.text((px, py), str(number), fill=(255, 255, 255), anchor="mm")
        draw.text((4, 4), f"t = {self.sim_time_s:5.1f} s, step {self.t}", fill=(0, 0, 0))
        return image

    def record(self) -> TrackRecord:
        if self._final is not None:
            return self._final
        robots = [
            RobotTrack(
                robot=r + 1,
                reached_goal=self._goal_time[r] is not None and self._at(r, self.goals[r]),
                time_to_goal_s=None if self._goal_time[r] is None else round(self._goal_time[r], 3),
                max_cross_track_error_m=round(self._cte_max[r], 4),
                rms_cross_track_error_m=round(math.sqrt(self._cte_sq[r] / max(1, self._cte_samples[r])), 4),
            )
            for r in range(len(self.robots))
        ]
        return TrackRecord(
            robots=robots,
            min_robot_distance_m=None if self._min_distance is None else round(self._min_distance, 4),
            robot_robot_contacts=self.robot_robot_contacts,
            robot_obstacle_contacts=self.robot_obstacle_contacts,
            contacts=list(self.contacts),
            failures=list(self.failures),
            interruptions=list(self.interruptions),
            plan_steps=self.plan_steps,
            sim_time_s=round(self.sim_time_s, 3),
            wall_time_s=round(self.wall_time_s, 3),
        )

    def close(self) -> None:
        if self._final is not None:
            return
        self._final = self.record()
        if self._gif_path is not None and self._frames:
            self._gif_path.parent.mkdir(parents=True, exist_ok=True)
            self._frames[0].save(
                self._gif_path,
                save_all=True,
                append_images=self._frames[1:],
                duration=round(1000 / (4 * self.settings.gif_fps)),
                loop=0,
            )
        self._p.disconnect()
