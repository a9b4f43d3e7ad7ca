"""Stage 5 on a physical model: Agilex LIMO robots in pybullet track the validated plan.

:class:`PybulletTracker` is an executor (``tracker=pybullet`` in ``dcte-run``); ``dcte-track``
runs it on the paths of a ``result.json``. pybullet is imported only when a simulation starts.

``tracker`` (the executor), ``simulation`` (the physics loop), ``lidar`` (the check before each
move), ``measurements`` (cross-track error, contacts, closest approach), ``record``
(``track.json``), ``render`` (``track.gif``), ``limo`` (the robot model), ``controller`` (its
waypoint law).
"""

from dcte_sb3.tracker.controller import WaypointController
from dcte_sb3.tracker.tracker import PybulletTracker, RobotTrack, TrackRecord, track_plan

__all__ = ["PybulletTracker", "RobotTrack", "TrackRecord", "WaypointController", "track_plan"]
