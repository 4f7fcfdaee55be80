"""Odometry from the robot's own estimate: what a policy may steer by, in sim and on the robot.

The env integrates the controller's estimated trunk velocity
(`semloco.control.ControllerDiagnostics.velocity_world_mps`, from leg kinematics and the IMU)
once per control tick, and take the heading from the IMU quaternion the robot reports, both
relative to the pose at ``reset``. The result is ``info["odom_x_m"]``, ``info["odom_y_m"]`` and
``info["odom_heading_rad"]``: the same signal in simulation and on the robot, so one policy
steers the same way on both.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.jit import kernel
from semloco.robot.geometry import quat_yaw_rad
from semloco.robot.types import PROPRIO_SLICES

_QUAT = PROPRIO_SLICES["quat_wxyz"]


def imu_yaw_rad(proprio: np.ndarray) -> float:
    """Yaw angle (rad) of the IMU quaternion (w, x, y, z) in ``proprio``
    (`semloco.robot.types.PROPRIO_SLICES`)."""
    return quat_yaw_rad(proprio[_QUAT])


class Odometry:
    """Dead reckoning in the frame of the pose the robot was reset in.

    `reset` fixes the start (``x0_m``, ``y0_m``; heading 0 along +x) and the IMU yaw that
    counts as heading 0; `advance` adds one tick of the controller's world-frame velocity,
    turned from the IMU's frame into the start frame.
    """

    def __init__(self) -> None:
        self.reset(0.0, 0.0, 0.0)

    def reset(self, x0_m: float, y0_m: float, imu_yaw0_rad: float) -> None:
        self.xy_m = np.array([float(x0_m), float(y0_m)])
        self._yaw0 = float(imu_yaw0_rad)
        c, s = math.cos(self._yaw0), math.sin(self._yaw0)
        self._to_start = np.array([[c, s], [-s, c]])  # R(−yaw0)

    def advance(self, velocity_world_mps: np.ndarray, dt_s: float) -> None:
        """Integrate one tick of the estimated velocity (only x, y are used)."""
        v = np.asarray(velocity_world_mps, float)
        if v.shape != (3,):
            raise ValueError(f"velocity_world_mps must have shape (3,), got {v.shape}")
        _advance(self.xy_m, self._to_start, v, float(dt_s))

    def heading_rad(self, proprio: np.ndarray) -> float:
        """The IMU yaw relative to the yaw at `reset`, wrapped to (−π, π]."""
        d = imu_yaw_rad(proprio) - self._yaw0
        return math.atan2(math.sin(d), math.cos(d))

    def info(self, proprio: np.ndarray) -> dict:
        """The ``odom_*`` info keys (rounded to 1 nm / 1 nrad, like the env's positions)."""
        return {
            "odom_x_m": round(float(self.xy_m[0]), 9),
            "odom_y_m": round(float(self.xy_m[1]), 9),
            "odom_heading_rad": round(self.heading_rad(proprio), 9),
        }


@kernel
def _advance(xy, to_start, v, dt_s) -> None:
    """``xy += (R v[:2]) dt`` in place."""
    dx = to_start[0, 0] * v[0] + to_start[0, 1] * v[1]
    dy = to_start[1, 0] * v[0] + to_start[1, 1] * v[1]
    xy[0] += dx * dt_s
    xy[1] += dy * dt_s
