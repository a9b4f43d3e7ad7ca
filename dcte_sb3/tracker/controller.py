"""The (v, omega) law that drives a LIMO to its next waypoint, as the paper drives it over ROS.

Pure geometry, no simulator: the tracker feeds it the robot's pose and target each control tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def wrap_angle(angle: float) -> float:
    """The same angle in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class WaypointController:
    """Follow the segment from one cell centre to the next and stop on the second.

    The heading aims at a point ``lookahead_m`` ahead on the segment (pure pursuit), so a robot
    pushed off the line steers back to it instead of cutting toward the end point. While the
    heading error exceeds ``turn_in_place_rad`` the robot only turns; within ``reverse_range_m``
    of the end with the end behind it, it backs up rather than circling round.

    :param speed_mps: cruise speed (the paper drove LIMO at 0.02 m/s; LIMO's top speed is 1 m/s).
    :param max_omega: angular speed limit, rad/s.
    :param heading_gain: omega per radian of heading error.
    :param approach_gain: speed per metre of remaining distance, so the robot slows to stop on
        the cell centre instead of overshooting it.
    :param min_speed_mps: the slowest approach, so the last centimetres do not take forever.
    :param turn_in_place_rad: heading error above which the robot turns on the spot.
    :param lookahead_m: how far ahead on the segment the heading aims (pure pursuit).
    :param reverse_range_m: distance to the end within which a robot with the end behind it
        backs up.
    """

    speed_mps: float = 0.5
    max_omega: float = 1.5
    heading_gain: float = 3.0
    turn_in_place_rad: float = 0.15
    lookahead_m: float = 0.4
    reverse_range_m: float = 0.3
    approach_gain: float = 1.5
    min_speed_mps: float = 0.05

    def __post_init__(self) -> None:
        for name in ("speed_mps", "max_omega", "heading_gain", "lookahead_m", "approach_gain", "min_speed_mps"):
            if not getattr(self, name) > 0:
                raise ValueError(f"controller {name} must be positive, got {getattr(self, name)}")
        if not 0 < self.turn_in_place_rad < math.pi / 2:
            raise ValueError(f"controller turn_in_place_rad must be in (0, pi/2), got {self.turn_in_place_rad}")

    def command(
        self, pose: tuple[float, float, float], start: tuple[float, float], end: tuple[float, float]
    ) -> tuple[float, float]:
        """(v, omega) for a robot at ``pose`` = (x, y, yaw) on the segment ``start`` -> ``end``."""
        x, y, yaw = pose
        aim = self._aim(x, y, start, end)
        distance = math.hypot(end[0] - x, end[1] - y)
        error = wrap_angle(math.atan2(aim[1] - y, aim[0] - x) - yaw)
        speed = min(self.speed_mps, max(self.min_speed_mps, self.approach_gain * distance))
        if distance < self.reverse_range_m and abs(error) > math.pi / 2:
            error = wrap_angle(error - math.pi)
            speed = -speed
        omega = max(-self.max_omega, min(self.max_omega, self.heading_gain * error))
        if abs(error) > self.turn_in_place_rad:
            return 0.0, omega
        return speed * math.cos(error), omega

    def _aim(self, x: float, y: float, start: tuple[float, float], end: tuple[float, float]) -> tuple[float, float]:
        dx, dy = end[0] - start[0], end[1] - start[1]
        length = math.hypot(dx, dy)
        if length == 0:
            return end
        along = ((x - start[0]) * dx + (y - start[1]) * dy) / length + self.lookahead_m
        if along >= length:
            return end
        along = max(along, 0.0)
        return start[0] + dx * along / length, start[1] + dy * along / length

    def nominal_step_s(self, cell_size_m: float) -> float:
        """Time for one cell at cruise speed after a half turn: a yardstick for step time-outs."""
        return cell_size_m / self.speed_mps + math.pi / self.max_omega
