"""Swing-leg trajectory: lift-off → apex at SH → Raibert landing (pure functions)."""

from __future__ import annotations

import numpy as np

from semloco.control.geometry import yaw_cross

RAIBERT_CLIP_M = np.array([0.15, 0.1, 0.05])
"""Largest landing offset from the neutral foothold per axis (authors' controller)."""


def raibert_landing(
    neutral_pos: np.ndarray,
    base_vel: np.ndarray,
    desired_vel: np.ndarray,
    yaw_rate_radps: float,
    stance_duration_s: float,
    base_height_m: float,
    feedback_gain: float,
    gravity_mps2: float = 9.81,
) -> np.ndarray:
    """Landing positions (base frame) by the Raibert heuristic with velocity feedback.

    ``p_land = p_neutral + v̄ T_st / 2 + k √(h/g) (v − v̄_base)``, with ``v̄`` the desired
    velocity of the hip (forward speed plus ``ω × p_neutral``), the offset clipped per axis to
    `RAIBERT_CLIP_M`. Only x and y change; z stays at the neutral height. ``neutral_pos`` is
    one foothold (3,) or one per leg (n, 3).
    """
    v_hip_des = desired_vel + yaw_cross(yaw_rate_radps, neutral_pos)
    offset = 0.5 * stance_duration_s * v_hip_des
    # the turning part is common to v and v̄, so the feedback sees the base velocity error only
    offset = offset + feedback_gain * np.sqrt(base_height_m / gravity_mps2) * (base_vel - desired_vel)
    offset[..., 2] = 0.0
    return neutral_pos + np.minimum(np.maximum(offset, -RAIBERT_CLIP_M), RAIBERT_CLIP_M)


def hermite(p0: np.ndarray | float, v0, p1, v1, s: float, duration_s: float):
    """Cubic Hermite curve from ``(p0, v0)`` to ``(p1, v1)`` over ``duration_s``.

    Returns the position and time derivative at progress ``s ∈ [0, 1]``; ``v0``, ``v1`` are
    time derivatives at the ends.
    """
    T = duration_s
    s2, s3 = s * s, s * s * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    d00, d10, d01, d11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s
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
    s = min(max(s, 0.0), 1.0)
    horizontal, dhorizontal = hermite(lift_off, end_vel, landing, end_vel, s, duration_s)
    h0 = float(up @ lift_off)
    h1 = float(up @ landing)
    apex = h1 + apex_height_m
    half = 0.5 * duration_s
    if s < 0.5:
        height, dheight = hermite(h0, vertical_speed_mps, apex, 0.0, 2.0 * s, half)
    else:
        height, dheight = hermite(apex, 0.0, h1, -vertical_speed_mps, 2.0 * s - 1.0, half)
    # replace the horizontal curve's component along `up` by the vertical profile
    pos = horizontal + (height - float(up @ horizontal)) * up
    vel = dhorizontal + (dheight - float(up @ dhorizontal)) * up
    return pos, vel
