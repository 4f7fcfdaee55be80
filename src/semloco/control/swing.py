"""Swing-leg trajectory: lift-off → apex at SH → Raibert landing (pure functions).

The per-leg arithmetic is in compiled kernels (`semloco.jit`): the foot-target stage
calls them for each swinging leg on every tick.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.jit import as_array, kernel

RAIBERT_CLIP_M = np.array([0.15, 0.1, 0.05])
"""Largest landing offset from the neutral foothold per axis (authors' controller)."""
STANDARD_GRAVITY_MPS2 = 9.81
"""Gravity the Raibert feedback term scales with (m/s²)."""


def raibert_landing(
    neutral_pos: np.ndarray,
    base_vel: np.ndarray,
    desired_vel: np.ndarray,
    yaw_rate_radps: float,
    stance_duration_s: float,
    base_height_m: float,
    feedback_gain: float,
    gravity_mps2: float = STANDARD_GRAVITY_MPS2,
) -> np.ndarray:
    """Landing positions (base frame) by the Raibert heuristic with velocity feedback.

    ``p_land = p_neutral + v̄ T_st / 2 + k √(h/g) (v − v̄_base)``, with ``v̄`` the desired
    velocity of the hip (forward speed plus ``ω × p_neutral``), the offset clipped per axis to
    `RAIBERT_CLIP_M`. Only x and y change; z stays at the neutral height. ``neutral_pos`` is
    one foothold (3,) or one per leg (n, 3).
    """
    neutral = np.asarray(neutral_pos, float)
    k = feedback_gain * math.sqrt(base_height_m / gravity_mps2)
    vb, vd = as_array("base_vel", base_vel, (3,)), as_array("desired_vel", desired_vel, (3,))
    rows = [
        raibert_foothold(row, vb, vd, float(yaw_rate_radps), float(stance_duration_s), k)
        for row in as_array("neutral_pos", neutral.reshape(-1, 3), (None, 3))
    ]
    return np.array(rows).reshape(neutral.shape)


@kernel
def raibert_foothold(neutral, vb, vd, yaw_rate, stance_s, gain) -> np.ndarray:
    """`raibert_landing` of one foothold (3,); ``gain`` is ``k √(h/g)``."""
    half = 0.5 * stance_s
    # v̄_hip = v̄ + ω × p_neutral; the turning part is common to v and v̄, so the feedback
    # sees the base velocity error only
    o0 = half * (vd[0] + -yaw_rate * neutral[1]) + gain * (vb[0] - vd[0])
    o1 = half * (vd[1] + yaw_rate * neutral[0]) + gain * (vb[1] - vd[1])
    c0, c1 = RAIBERT_CLIP_M[0], RAIBERT_CLIP_M[1]
    out = np.empty(3)
    out[0] = neutral[0] + min(max(o0, -c0), c0)
    out[1] = neutral[1] + min(max(o1, -c1), c1)
    out[2] = neutral[2] + 0.0
    return out


@kernel
def _hermite_basis(s: float) -> tuple[float, float, float, float, float, float, float, float]:
    s2, s3 = s * s, s * s * s
    return (
        2 * s3 - 3 * s2 + 1,
        s3 - 2 * s2 + s,
        -2 * s3 + 3 * s2,
        s3 - s2,
        6 * s2 - 6 * s,
        3 * s2 - 4 * s + 1,
        -6 * s2 + 6 * s,
        3 * s2 - 2 * s,
    )


@kernel
def hermite(p0, v0, p1, v1, s: float, duration_s: float):
    """Cubic Hermite curve from ``(p0, v0)`` to ``(p1, v1)`` over ``duration_s``.

    Returns the position and time derivative at progress ``s ∈ [0, 1]``; ``v0``, ``v1`` are
    time derivatives at the ends. The ends are floats or arrays of one shape.
    """
    T = duration_s
    h00, h10, h01, h11, d00, d10, d01, d11 = _hermite_basis(s)
    pos = h00 * p0 + h10 * T * v0 + h01 * p1 + h11 * T * v1
    vel = (d00 * p0 + d10 * T * v0 + d01 * p1 + d11 * T * v1) / T
    return pos, vel


def swing_point(
    lift_off: np.ndarray,
    landing: np.ndarray,
    apex_height_m: float,
    up: np.ndarray,
    s: float,
    duration_s: float,
    end_vel: np.ndarray,
    vertical_speed_mps: float = 0.5,
) -> tuple[np.ndarray, np.ndarray]:
    """Position on the swing curve and its time derivative at progress ``s ∈ [0, 1]``.

    Three key points (paper App. A): lift-off, apex ``apex_height_m`` above the landing
    height at ``s = 0.5``, and landing. Horizontally the foot follows one cubic Hermite curve
    from lift-off to landing whose end velocities are ``end_vel`` (relative to the base; pass
    ``−v̄`` so the foot leaves and meets the ground at ground speed instead of scuffing it).
    Along ``up`` two Hermite halves rise at ``vertical_speed_mps`` off the ground, stop at
    the apex, and come down to meet the ground at that same speed: firm but not slamming.
    """
    return swing_kernel(
        as_array("lift_off", lift_off, (3,)),
        as_array("landing", landing, (3,)),
        float(apex_height_m),
        as_array("up", up, (3,)),
        float(s),
        float(duration_s),
        as_array("end_vel", end_vel, (3,)),
        float(vertical_speed_mps),
    )


@kernel
def swing_kernel(lift_off, landing, apex_height_m, up, s, duration_s, end_vel, vertical_speed_mps):
    """`swing_point` on (3,) float arrays: returns new position and velocity arrays."""
    s = min(max(s, 0.0), 1.0)
    T = duration_s
    h00, h10, h01, h11, d00, d10, d01, d11 = _hermite_basis(s)
    pos, vel = np.empty(3), np.empty(3)
    for i in range(3):
        p0, p1, v = lift_off[i], landing[i], end_vel[i]
        pos[i] = h00 * p0 + h10 * T * v + h01 * p1 + h11 * T * v
        vel[i] = (d00 * p0 + d10 * T * v + d01 * p1 + d11 * T * v) / T
    h0 = up[0] * lift_off[0] + up[1] * lift_off[1] + up[2] * lift_off[2]
    h1 = up[0] * landing[0] + up[1] * landing[1] + up[2] * landing[2]
    apex = h1 + apex_height_m
    half = 0.5 * duration_s
    if s < 0.5:
        height, dheight = hermite(h0, vertical_speed_mps, apex, 0.0, 2.0 * s, half)
    else:
        height, dheight = hermite(apex, 0.0, h1, -vertical_speed_mps, 2.0 * s - 1.0, half)
    # replace the horizontal curve's component along `up` by the vertical profile
    along = height - (up[0] * pos[0] + up[1] * pos[1] + up[2] * pos[2])
    dalong = dheight - (up[0] * vel[0] + up[1] * vel[1] + up[2] * vel[2])
    for i in range(3):
        pos[i] += along * up[i]
        vel[i] += dalong * up[i]
    return pos, vel
