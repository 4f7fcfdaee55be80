"""Swing-leg trajectory: lift-off → apex at SH → Raibert landing (pure functions)."""

from __future__ import annotations

import math

import numpy as np

RAIBERT_CLIP_M = np.array([0.15, 0.1, 0.05])
"""Largest landing offset from the neutral foothold per axis (authors' controller)."""
_RAIBERT_CLIP = tuple(RAIBERT_CLIP_M.tolist())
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
    vb, vd = np.asarray(base_vel, float).tolist(), np.asarray(desired_vel, float).tolist()
    rows = [
        raibert_floats(row, vb, vd, yaw_rate_radps, stance_duration_s, k)
        for row in neutral.reshape(-1, 3).tolist()
    ]
    return np.array(rows).reshape(neutral.shape)


def raibert_floats(
    neutral: list[float], vb: list[float], vd: list[float], yaw_rate: float, stance_s: float, gain: float
) -> list[float]:
    """`raibert_landing` of one foothold on Python floats; ``gain`` is ``k √(h/g)``."""
    n0, n1, n2 = neutral
    half = 0.5 * stance_s
    # v̄_hip = v̄ + ω × p_neutral; the turning part is common to v and v̄, so the feedback
    # sees the base velocity error only
    o0 = half * (vd[0] + -yaw_rate * n1) + gain * (vb[0] - vd[0])
    o1 = half * (vd[1] + yaw_rate * n0) + gain * (vb[1] - vd[1])
    c0, c1, _ = _RAIBERT_CLIP
    return [n0 + min(max(o0, -c0), c0), n1 + min(max(o1, -c1), c1), n2 + 0.0]


def _hermite_basis(s: float) -> tuple[float, ...]:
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


def hermite(p0: np.ndarray | float, v0, p1, v1, s: float, duration_s: float):
    """Cubic Hermite curve from ``(p0, v0)`` to ``(p1, v1)`` over ``duration_s``.

    Returns the position and time derivative at progress ``s ∈ [0, 1]``; ``v0``, ``v1`` are
    time derivatives at the ends.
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
    pos, vel = swing_floats(
        *(np.asarray(v, float).tolist() for v in (lift_off, landing)),
        apex_height_m,
        np.asarray(up, float).tolist(),
        float(s),
        duration_s,
        np.asarray(end_vel, float).tolist(),
        vertical_speed_mps,
    )
    return np.array(pos), np.array(vel)


def swing_floats(
    lift_off: list[float],
    landing: list[float],
    apex_height_m: float,
    up: list[float],
    s: float,
    duration_s: float,
    end_vel: list[float],
    vertical_speed_mps: float,
) -> tuple[list[float], list[float]]:
    """`swing_point` on Python floats (3-lists): numpy costs ~1 µs per call on 3-vectors."""
    s = min(max(s, 0.0), 1.0)
    T = duration_s
    h00, h10, h01, h11, d00, d10, d01, d11 = _hermite_basis(s)
    horizontal, dhorizontal = [], []
    for p0, p1, v in zip(lift_off, landing, end_vel, strict=True):
        horizontal.append(h00 * p0 + h10 * T * v + h01 * p1 + h11 * T * v)
        dhorizontal.append((d00 * p0 + d10 * T * v + d01 * p1 + d11 * T * v) / T)
    u0, u1, u2 = up
    h0 = u0 * lift_off[0] + u1 * lift_off[1] + u2 * lift_off[2]
    h1 = u0 * landing[0] + u1 * landing[1] + u2 * landing[2]
    apex = h1 + apex_height_m
    half = 0.5 * duration_s
    if s < 0.5:
        height, dheight = hermite(h0, vertical_speed_mps, apex, 0.0, 2.0 * s, half)
    else:
        height, dheight = hermite(apex, 0.0, h1, -vertical_speed_mps, 2.0 * s - 1.0, half)
    # replace the horizontal curve's component along `up` by the vertical profile
    along = height - (u0 * horizontal[0] + u1 * horizontal[1] + u2 * horizontal[2])
    dalong = dheight - (u0 * dhorizontal[0] + u1 * dhorizontal[1] + u2 * dhorizontal[2])
    return [x + along * u for x, u in zip(horizontal, up, strict=True)], [
        x + dalong * u for x, u in zip(dhorizontal, up, strict=True)
    ]
