"""Small rotation and vector helpers, written for 3-vectors and (n, 3) stacks.

numpy's general routines (``np.cross``, ``np.linalg.norm``) cost 10–20 µs per call on
arrays this small; these do the same arithmetic directly, which matters at 400 Hz.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.jit import kernel


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` of two 3-vectors."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def cross_rows(rows: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``rows[i] × v`` for a stack of vectors ``rows`` (n, 3) and one vector ``v`` (3,)."""
    return rows @ _skew3(v)


def yaw_cross(yaw_rate: float, p: np.ndarray) -> np.ndarray:
    """``(0, 0, ω) × p`` for one vector (3,) or a stack (n, 3): ``ω (−p_y, p_x, 0)``."""
    out = np.zeros_like(p)
    out[..., 0] = -yaw_rate * p[..., 1]
    out[..., 1] = yaw_rate * p[..., 0]
    return out


def _skew3(v: np.ndarray) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices: ``skew(a) @ b == a × b``; (3,) → (3, 3), (n, 3) → (n, 3, 3)."""
    v = np.asarray(v, float)
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def normalized(v: np.ndarray) -> np.ndarray:
    """``v / |v|`` for a 3-vector (a zero vector is returned unchanged)."""
    n = math.sqrt(float(v @ v))
    return v / n if n > 0.0 else v


def quat_to_matrix(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix (base → world) of a quaternion (w, x, y, z); normalises it first."""
    return quat_matrix(np.asarray(q_wxyz, float))


@kernel
def quat_matrix(q) -> np.ndarray:
    """`quat_to_matrix` of a float64 (4,) quaternion (w, x, y, z): the kernel other kernels call."""
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return R


@kernel
def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (ZYX convention) of a rotation matrix."""
    rpy = np.empty(3)
    rpy[0] = math.atan2(R[2, 1], R[2, 2])
    rpy[1] = math.asin(min(max(-R[2, 0], -1.0), 1.0))
    rpy[2] = math.atan2(R[1, 0], R[0, 0])
    return rpy


@kernel
def yaw_of(R_wb: np.ndarray) -> float:
    """Heading (rad) of a rotation matrix: the angle of its x axis in the world's xy plane.

    For ``R = quat_to_matrix(q)`` this is `semloco.robot.geometry.quat_yaw_rad` of the unit
    quaternion ``q / |q|``, bit for bit (the same products and sums).
    """
    return math.atan2(R_wb[1, 0], R_wb[0, 0])


@kernel
def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped into ``[−π, π)``."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
