"""What a tracked run measured (``track.json``): per robot, and over the whole run."""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

TRACK_FILE = "track.json"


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


def write_track(path: Path, record: TrackRecord) -> Path:
    """Write ``track.json`` atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(path.suffix + ".partial")
    partial.write_text(json.dumps(record.to_dict(), indent=2) + "\n")
    os.replace(partial, path)
    return path
