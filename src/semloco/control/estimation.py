"""State estimation from what the A1 measures: base velocity and ground orientation.

`GroundEstimator` and `VelocityEstimator` are the filters; `StateEstimator` is the estimate
stage of a controller tick, which feeds them from the tick's measurement and schedule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semloco.control.gait import LegMode
from semloco.control.stages import Schedule, Sensed, TickEstimate
from semloco.robot.a1 import NUM_LEGS

GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])
_GRAVITY = tuple(GRAVITY_WORLD.tolist())


def fit_ground_normal(contact_pos_base: np.ndarray) -> tuple[np.ndarray, float]:
    """Ground plane from the last contact positions of the feet (paper App. A).

    Solves ``min_n ‖[p₁ … p₄]ᵀ n − 1‖²`` by least squares; the plane is ``nᵀp = 1``.

    Returns
    -------
    up : (3,) unit normal pointing away from the ground (towards the base), base frame.
    height_m : distance of the base-frame origin from the plane.
    """
    n0, n1, n2 = _plane_floats(contact_pos_base)
    norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    # the origin (base) is on the side nᵀp < 1, i.e. the normal n points from the base to the ground
    return np.array([-n0 / norm, -n1 / norm, -n2 / norm]), 1.0 / norm


def _plane_floats(P: np.ndarray) -> tuple[float, float, float]:
    """``n`` of the plane ``nᵀp = 1`` through the rows of ``P`` (least squares), by Cramer's rule.

    The normal equations' 3 × 3 matrix PᵀP is well conditioned (the feet span a plane that
    does not pass through the base), and `numpy.linalg.solve` costs ~5 µs on it.
    """
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = (P.T @ P).tolist()
    b0, b1, b2 = P.sum(axis=0).tolist()
    c00, c01, c02 = a11 * a22 - a12 * a21, a12 * a20 - a10 * a22, a10 * a21 - a11 * a20
    c11, c12, c22 = a00 * a22 - a02 * a20, a01 * a20 - a00 * a21, a00 * a11 - a01 * a10
    det = a00 * c00 + a01 * c01 + a02 * c02
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) / det,
        (c01 * b0 + c11 * b1 + c12 * b2) / det,
        (c02 * b0 + c12 * b1 + c22 * b2) / det,
    )


@dataclass(frozen=True)
class GroundEstimatorConfig:
    """Settings of `GroundEstimator`.

    Attributes
    ----------
    smoothing : weight of the new estimate in an exponential filter of the normal, per update.
    max_tilt_rad : the estimated ground is never tilted more than this from the gravity-up axis.
    """

    smoothing: float = 0.02
    max_tilt_rad: float = 0.45


class GroundEstimator:
    """Tracks the ground plane under the robot from the feet's last contact positions.

    Each foot's position (base frame) is recorded while it is in contact; the plane through
    the four latest records gives the ground normal in the base frame, rotated to the world
    by the IMU orientation and low-pass filtered in the world frame.
    """

    def __init__(self, config: GroundEstimatorConfig | None = None):
        self.config = config or GroundEstimatorConfig()
        self.reset()

    def reset(self, contact_pos_base: np.ndarray | None = None) -> None:
        self.contact_pos_base = (
            np.array(contact_pos_base, float)
            if contact_pos_base is not None
            else np.array(
                [[0.18, -0.13, -0.27], [0.18, 0.13, -0.27], [-0.18, -0.13, -0.27], [-0.18, 0.13, -0.27]]
            )
        )
        self.up_world = np.array([0.0, 0.0, 1.0])

    def update(self, R_wb: np.ndarray, foot_pos_base: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
        """Record contact positions and return the filtered ground normal in the world frame."""
        np.copyto(self.contact_pos_base, foot_pos_base, where=in_contact[:, None])
        # contacts were recorded in the base frame at different times; rotate all with the
        # current attitude, which is exact on rigid ground while the feet stay put
        n = _plane_floats(self.contact_pos_base)
        norm = -math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        up_base = [n[0] / norm, n[1] / norm, n[2] / norm]
        a = self.config.smoothing
        f = [
            (1.0 - a) * u + a * (r0 * up_base[0] + r1 * up_base[1] + r2 * up_base[2])
            for u, (r0, r1, r2) in zip(self.up_world.tolist(), R_wb.tolist(), strict=True)
        ]
        norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        f = [x / norm for x in f] if norm > 0.0 else f
        max_tilt = self.config.max_tilt_rad
        if f[2] < math.cos(max_tilt):
            horiz = max(math.hypot(f[0], f[1]), 1e-9)
            f = [math.sin(max_tilt) * (f[0] / horiz), math.sin(max_tilt) * (f[1] / horiz), math.cos(max_tilt)]
        self.up_world = np.array(f)
        return self.up_world

    def ground_frame(self, R_wb: np.ndarray) -> np.ndarray:
        """Rotation ``R_wg`` of the yaw-aligned ground frame: z = ground normal, x = heading."""
        z0, z1, z2 = self.up_world.tolist()
        h0, h1, h2 = R_wb[:, 0].tolist()
        along = h0 * z0 + h1 * z1 + h2 * z2
        x0, x1, x2 = h0 - along * z0, h1 - along * z1, h2 - along * z2
        norm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        if norm > 0.0:
            x0, x1, x2 = x0 / norm, x1 / norm, x2 / norm
        y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0
        return np.array([[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]])


@dataclass(frozen=True)
class VelocityEstimatorConfig:
    """Noise settings of the velocity Kalman filter.

    Attributes
    ----------
    process_noise_mps : velocity uncertainty added by each accelerometer prediction step (m/s).
    leg_noise_mps : measurement noise of one leg's kinematic velocity (m/s).
    window : length of the moving average applied to the filtered velocity (ticks).
    """

    process_noise_mps: float = 0.002
    leg_noise_mps: float = 0.1
    window: int = 20


class VelocityEstimator:
    """Base linear velocity from the accelerometer and stance-leg kinematics (Kalman filter).

    Prediction: ``v ← v + (R a_meas + g) Δt``. Measurement: each stance foot is assumed
    static, so ``v = −R (J q̇ + ω × p)`` (world frame); their mean is fused with a covariance
    that is the same for every axis (so the filter is three identical scalar filters).
    """

    def __init__(self, config: VelocityEstimatorConfig | None = None):
        self.config = config or VelocityEstimatorConfig()
        self.reset()

    def reset(self, velocity_world: np.ndarray | None = None) -> None:
        self.v_world = np.zeros(3) if velocity_world is None else np.array(velocity_world, float)
        self.variance = 0.01
        self._window = np.tile(self.v_world, (self.config.window, 1))
        self._sum = self._window.sum(axis=0)
        self._k = 0
        self.filtered_world = self.v_world.copy()

    def update(
        self,
        dt_s: float,
        R_wb: np.ndarray,
        acc_base: np.ndarray,
        gyro_base: np.ndarray,
        foot_pos_base: np.ndarray,
        foot_vel_base: np.ndarray,
        trust: np.ndarray,
    ) -> np.ndarray:
        """One filter step; returns the (moving-average) velocity in the world frame.

        ``foot_vel_base`` is ``J q̇`` per leg: foot velocity relative to the base, base frame.
        ``trust`` (4,) in [0, 1] weighs each leg's measurement (0 for swing legs; low right
        after touchdown, while the foot still settles, as in MIT Cheetah 3's estimator).
        """
        return self._update_floats(
            dt_s,
            R_wb.tolist(),
            np.asarray(acc_base, float).tolist(),
            np.asarray(gyro_base, float).tolist(),
            np.asarray(foot_pos_base, float).tolist(),
            np.asarray(foot_vel_base, float).tolist(),
            np.asarray(trust, float).tolist(),
        )

    def _update_floats(self, dt_s, R, acc, gyro, foot_pos, foot_vel, trust) -> np.ndarray:
        """`update` on Python floats (3-lists, rows): numpy costs ~1 µs per call on 3-vectors."""
        cfg = self.config
        v = [
            x + (r0 * acc[0] + r1 * acc[1] + r2 * acc[2] + g) * dt_s
            for x, (r0, r1, r2), g in zip(self.v_world.tolist(), R, _GRAVITY, strict=True)
        ]
        self.variance += cfg.process_noise_mps**2
        total = sum(trust)
        if total > 1e-3:
            w0, w1, w2 = gyro
            m0 = m1 = m2 = 0.0
            for w, (p0, p1, p2), (u0, u1, u2) in zip(trust, foot_pos, foot_vel, strict=True):
                if w > 0:  # a static foot: v = −(J q̇ + ω × p), and ω × p = −p × ω
                    m0 += w * -(u0 - (p1 * w2 - p2 * w1))
                    m1 += w * -(u1 - (p2 * w0 - p0 * w2))
                    m2 += w * -(u2 - (p0 * w1 - p1 * w0))
            m0, m1, m2 = m0 / total, m1 / total, m2 / total
            r = cfg.leg_noise_mps**2 / total
            gain = self.variance / (self.variance + r)
            v = [x + gain * ((r0 * m0 + r1 * m1 + r2 * m2) - x) for x, (r0, r1, r2) in zip(v, R, strict=True)]
            self.variance *= 1.0 - gain
        self.v_world = np.array(v)
        # moving average as a running sum over a ring buffer
        self._sum += self.v_world - self._window[self._k]
        self._window[self._k] = self.v_world
        self._k = (self._k + 1) % len(self._window)
        self.filtered_world = self._sum / len(self._window)
        return self.filtered_world


def stance_trust(progress: np.ndarray, settle: float = 0.25, release: float = 0.1) -> np.ndarray:
    """Weight of a stance foot's kinematic velocity by stance progress ``s ∈ [0, 1)``.

    Ramps from 0 to 1 over the first ``settle`` of stance (the foot is still landing) and
    back to 0 over the last ``release`` (it starts to push off).
    """
    return np.clip(np.minimum(progress / settle, (1.0 - progress) / release), 0.0, 1.0)


class StateEstimator:
    """The estimate stage of a tick: ground plane and velocity from measured contacts only.

    Parameters
    ----------
    ground, velocity : the filters it feeds (their state is the estimator's state).
    foot_radius_m : foot sphere radius, between the foot centre and the ground.
    """

    def __init__(self, ground: GroundEstimator, velocity: VelocityEstimator, foot_radius_m: float):
        self.ground = ground
        self.velocity = velocity
        self.foot_radius_m = foot_radius_m

    def update(self, dt_s: float, sensed: Sensed, schedule: Schedule, walking: bool) -> TickEstimate:
        """Advance both filters by one tick; ``walking`` weighs stance feet by their progress."""
        R_wb, feet = sensed.R_wb, sensed.feet_b_m
        support = schedule.loaded & sensed.contact
        up_world = self.ground.update(R_wb, feet, support)
        R_wg = self.ground.ground_frame(R_wb)
        R_bw = R_wb.T
        up_b = R_bw @ up_world
        if walking:
            trust = np.where(support & (schedule.modes == _STANCE), stance_trust(schedule.progress), 0.0)
        else:
            trust = support.astype(float)
        # a rolling foot sphere's centre moves although its contact point does not:
        # v_contact = v_centre + ω_foot × (−r·up), so take the rolling part out
        state = sensed.state
        twist = np.einsum("lij,lj->li", sensed.foot_jacobians6_b, state.dq.reshape(NUM_LEGS, 3))  # (v, ω)
        gyro = state.gyro_radps.tolist()
        r = self.foot_radius_m
        c0, c1, c2 = (r * u for u in up_b.tolist())
        contact_vel = []
        for v0, v1, v2, w0, w1, w2 in twist.tolist():
            w0, w1, w2 = gyro[0] + w0, gyro[1] + w1, gyro[2] + w2
            contact_vel.append([v0 - (w1 * c2 - w2 * c1), v1 - (w2 * c0 - w0 * c2), v2 - (w0 * c1 - w1 * c0)])
        feet_rows = feet.tolist()
        v_world = self.velocity._update_floats(
            dt_s, R_wb.tolist(), state.acc_mps2.tolist(), gyro, feet_rows, contact_vel, trust.tolist()
        )
        u0, u1, u2 = up_b.tolist()
        heights = [p0 * u0 + p1 * u1 + p2 * u2 for p0, p1, p2 in feet_rows]
        on_ground = [h for h, s in zip(heights, support.tolist(), strict=True) if s] or heights
        height = self.foot_radius_m - sum(on_ground) / len(on_ground)
        R_gw = R_wg.T
        return TickEstimate(
            R_wb=R_wb,
            R_wg=R_wg,
            R_gb=R_gw @ R_wb,
            up_world=up_world,
            up_b=up_b,
            gravity_b=-R_wb[2],
            height_m=height,
            v_world_mps=v_world,
            v_base_mps=R_bw @ v_world,
            v_ground_mps=R_gw @ v_world,
        )


_STANCE = int(LegMode.STANCE)
