"""The LIMO model in pybullet: load the bundled URDF and drive its four wheels from (v, omega)."""

from __future__ import annotations

import math
from importlib.resources import files

URDF_PATH = str(files("dcte_sb3.tracker") / "assets" / "limo.urdf")

# Agilex LIMO user manual; the URDF carries the same figures.
BODY_LENGTH_M, BODY_WIDTH_M, BODY_HEIGHT_M = 0.322, 0.220, 0.251
WHEELBASE_M, TRACK_M, WHEEL_RADIUS_M, MASS_KG = 0.200, 0.175, 0.045, 4.8
BODY_RADIUS_M = math.hypot(BODY_LENGTH_M, BODY_WIDTH_M) / 2  # the circle round the footprint
# Low friction along the axle lets the skid-steer body turn in place; with isotropic friction a
# body whose wheelbase exceeds its track does not turn on the spot (tests/test_tracker.py).
AXLE_FRICTION_SCALE = 0.2
WHEEL_TORQUE_NM = 2.0
LEFT_WHEELS, RIGHT_WHEELS = (
    ("front_left_wheel_joint", "rear_left_wheel_joint"),
    (
        "front_right_wheel_joint",
        "rear_right_wheel_joint",
    ),
)


class Limo:
    """One LIMO body in a pybullet client, driven like the real one by a (v, omega) command."""

    def __init__(
        self, bullet, x: float, y: float, yaw: float = 0.0, axle_friction_scale: float = AXLE_FRICTION_SCALE
    ) -> None:
        self._p = bullet
        self.body = bullet.loadURDF(URDF_PATH, [x, y, 0.001], bullet.getQuaternionFromEuler([0, 0, yaw]))
        joints = {bullet.getJointInfo(self.body, j)[1].decode(): j for j in range(bullet.getNumJoints(self.body))}
        self._left = [joints[name] for name in LEFT_WHEELS]
        self._right = [joints[name] for name in RIGHT_WHEELS]
        self._wheels = self._left + self._right
        for joint in self._wheels:
            bullet.changeDynamics(
                self.body, joint, lateralFriction=1.0, anisotropicFriction=[1.0, axle_friction_scale, 1.0]
            )

    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) of the body."""
        position, orientation = self._p.getBasePositionAndOrientation(self.body)
        return position[0], position[1], self._p.getEulerFromQuaternion(orientation)[2]

    def drive(self, v: float, omega: float) -> None:
        """Wheel speeds of a differential drive: each side turns at (v -/+ omega * track / 2) / r."""
        left = (v - omega * TRACK_M / 2) / WHEEL_RADIUS_M
        right = (v + omega * TRACK_M / 2) / WHEEL_RADIUS_M
        self._p.setJointMotorControlArray(
            self.body,
            self._wheels,
            self._p.VELOCITY_CONTROL,
            targetVelocities=[left, left, right, right],
            forces=[WHEEL_TORQUE_NM] * 4,
        )

    def stop(self) -> None:
        self.drive(0.0, 0.0)
