"""Attitude helpers on (w, x, y, z) quaternions, for every layer above the robot's.

`quat_yaw_rad` is semloco's one heading-of-a-quaternion formula: the env's odometry, the
walk's heading, the demonstrator and the policies read the IMU's or the simulator's
quaternion through it. It is a compiled kernel (`semloco.jit`), so other kernels call it too;
from Python it costs about as much as the plain-Python formula.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.jit import kernel


@kernel
def quat_yaw_rad(q_wxyz) -> float:
    """Yaw (rad, ZYX convention, in ``[−π, π]``) of a (w, x, y, z) quaternion.

    ``atan2(2 (w z + x y), 1 − 2 (y² + z²))`` in float64, on the four entries as given (no
    normalisation: a unit quaternion's heading; any other's differs in the last bits from
    its normalised one's).

    Parameters
    ----------
    q_wxyz : the quaternion, a (4,) array (float32 entries are widened to float64 first) or
        a 4-tuple of floats.
    """
    # np.float64, not float(): compiled, float() keeps a float32 entry in float32
    w, x, y, z = (np.float64(q_wxyz[0]), np.float64(q_wxyz[1]), np.float64(q_wxyz[2]), np.float64(q_wxyz[3]))
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
