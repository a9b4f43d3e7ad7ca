"""The per-tick measurements of a tracked run: cross-track error, contacts, closest approach and
the time each robot reached its goal."""

from __future__ import annotations

import math
from collections.abc import Sequence

from dcte_sb3.tracker.limo import BODY_RADIUS_M
from dcte_sb3.tracker.record import RobotTrack, TrackRecord
from dcte_sb3.world.grid import Cell

# how far a robot can move in one control tick, at most (positions are read before the tick)
POSITION_SLACK_M = 0.05


class TrackMeasurements:
    """Accumulates what ``track.json`` reports, tick by tick, for ``len(starts)`` robots."""

    def __init__(self, starts: Sequence[Cell], goals: Sequence[Cell]) -> None:
        n = len(starts)
        self.goals = tuple(goals)
        self._cte_max = [0.0] * n
        self._cte_sq = [0.0] * n
        self._cte_samples = [0] * n
        self.goal_time: list[float | None] = [0.0 if c == g else None for c, g in zip(starts, goals)]
        self.min_distance: float | None = None
        self._touching: set[tuple[int, int]] = set()
        self.robot_robot_contacts = 0
        self.robot_obstacle_contacts = 0
        self.contacts: list[str] = []

    def cross_track(self, robot: int, x: float, y: float, start, end) -> None:
        """Distance from the robot to its current segment (its cell centre while it waits)."""
        (ax, ay), (bx, by) = start, end
        dx, dy = bx - ax, by - ay
        length_sq = dx * dx + dy * dy
        s = 0.0 if length_sq == 0 else min(1.0, max(0.0, ((x - ax) * dx + (y - ay) * dy) / length_sq))
        error = math.hypot(x - (ax + s * dx), y - (ay + s * dy))
        self._cte_max[robot] = max(self._cte_max[robot], error)
        self._cte_sq[robot] += error * error
        self._cte_samples[robot] += 1

    def count_contacts(
        self, client, plane: int, robot_index: dict[int, int], obstacles: dict[int, Cell], sim_time_s: float, step: int
    ) -> None:
        """The contacts after a tick, each counted once per touch (the ground plane aside)."""
        touching = set()
        for point in client.getContactPoints():
            a, b = point[1], point[2]
            if plane in (a, b):
                continue
            touching.add((min(a, b), max(a, b)))
        for pair in touching - self._touching:
            a, b = pair
            if a in robot_index and b in robot_index:
                self.robot_robot_contacts += 1
                i, j = sorted((robot_index[a] + 1, robot_index[b] + 1))
                self.contacts.append(f"robots {i} and {j} touched at {sim_time_s:.2f} s (step {step})")
            else:
                robot, box = (a, b) if a in robot_index else (b, a)
                self.robot_obstacle_contacts += 1
                self.contacts.append(
                    f"robot {robot_index[robot] + 1} touched obstacle {list(obstacles[box])} "
                    f"at {sim_time_s:.2f} s (step {step})"
                )
        self._touching = touching

    def closest_approach(
        self, client, bodies: Sequence[int], positions: list[tuple[float, float]], cell_m: float
    ) -> None:
        """The closest robot-robot distance so far, after a tick."""
        # Two bodies are at least their centre distance minus both footprint radii apart, so a
        # pair that cannot beat the closest approach so far is not asked for its closest points.
        reach = 2 * cell_m if self.min_distance is None else self.min_distance
        for i in range(len(bodies)):
            for j in range(i + 1, len(bodies)):
                if math.dist(positions[i], positions[j]) - 2 * BODY_RADIUS_M - POSITION_SLACK_M > reach:
                    continue
                points = client.getClosestPoints(bodies[i], bodies[j], 2 * cell_m)
                if points:
                    distance = max(0.0, min(point[8] for point in points))
                    self.min_distance = distance if self.min_distance is None else min(self.min_distance, distance)

    def step_finished(self, targets: Sequence[Cell], moving: Sequence[bool], sim_time_s: float) -> None:
        """After a plan step: a robot that moved onto its goal (or waits there) has reached it."""
        for r, target in enumerate(targets):
            if target == self.goals[r]:
                if moving[r] or self.goal_time[r] is None:
                    self.goal_time[r] = sim_time_s
            else:
                self.goal_time[r] = None

    def record(
        self,
        at_goal: Sequence[bool],
        failures: list[str],
        interruptions: list[dict],
        plan_steps: int,
        sim_time_s: float,
        wall_time_s: float,
    ) -> TrackRecord:
        robots = [
            RobotTrack(
                robot=r + 1,
                reached_goal=self.goal_time[r] is not None and at_goal[r],
                time_to_goal_s=None if self.goal_time[r] is None else round(self.goal_time[r], 3),
                max_cross_track_error_m=round(self._cte_max[r], 4),
                rms_cross_track_error_m=round(math.sqrt(self._cte_sq[r] / max(1, self._cte_samples[r])), 4),
            )
            for r in range(len(self.goals))
        ]
        return TrackRecord(
            robots=robots,
            min_robot_distance_m=None if self.min_distance is None else round(self.min_distance, 4),
            robot_robot_contacts=self.robot_robot_contacts,
            robot_obstacle_contacts=self.robot_obstacle_contacts,
            contacts=list(self.contacts),
            failures=list(failures),
            interruptions=list(interruptions),
            plan_steps=plan_steps,
            sim_time_s=round(sim_time_s, 3),
            wall_time_s=round(wall_time_s, 3),
        )
