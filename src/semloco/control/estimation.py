"""State estimation from what the A1 measures: base velocity and ground orientation.

`GroundEstimator` and `VelocityEstimator` are the filters; `semloco.control.state_estimator`
feeds them from a tick's measurement and schedule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from semloco.config import KEYED_OFF
from semloco.jit import as_array, kernel
from semloco.robot import a1

GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])


def fit_ground_normal(contact_pos_base: np.ndarray) -> tuple[np.ndarray, float]:
    """Ground plane from the last contact positions of the feet (paper App. A).

    Solves ``min_n ‖[p₁ … p₄]ᵀ n − 1‖²`` by least squares; the plane is ``nᵀp = 1``.

    Returns
    -------
    up : (3,) unit normal pointing away from the ground (towards the base), base frame.
    height_m : distance of the base-frame origin from the plane.
    """
    n = _plane_normal(as_array("contact_pos_base", contact_pos_base, (None, 3)))
    norm = math.sqrt(float(n @ n))
    # the origin (base) is on the side nᵀp < 1, i.e. the normal n points from the base to the ground
    return -n / norm, 1.0 / norm


@kernel
def _plane_normal(P: np.ndarray) -> np.ndarray:
    """``n`` of the plane ``nᵀp = 1`` through the rows of ``P`` (least squares), by Cramer's rule.

    The normal equations' 3 × 3 matrix PᵀP is well conditioned (the feet span a plane that
    does not pass through the base).
    """
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for row in range(P.shape[0]):
        for i in range(3):
            b[i] += P[row, i]
            for j in range(3):
                A[i, j] += P[row, i] * P[row, j]
    c00, c01, c02 = (
        A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1],
        A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2],
        A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0],
    )
    c11, c12 = A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0], A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]
    c22 = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    n = np.empty(3)
    n[0] = (c00 * b[0] + c01 * b[1] + c02 * b[2]) / det
    n[1] = (c01 * b[0] + c11 * b[1] + c12 * b[2]) / det
    n[2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det
    return n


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
        """Forget the recorded contacts (default: four feet `a1.STAND_HEIGHT_M` below the base)
        and the normal (up)."""
        h = a1.STAND_HEIGHT_M
        self.contact_pos_base = (
            np.array(contact_pos_base, float)
            if contact_pos_base is not None
            else np.array([[0.18, -0.13, -h], [0.18, 0.13, -h], [-0.18, -0.13, -h], [-0.18, 0.13, -h]])
        )
        self.up_world = np.array([0.0, 0.0, 1.0])

    def update(self, R_wb: np.ndarray, foot_pos_base: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
        """Record contact positions and return the filtered ground normal in the world frame."""
        legs = self.contact_pos_base.shape[0]
        in_contact = np.asarray(in_contact, bool)
        if in_contact.shape != (legs,):
            raise ValueError(f"in_contact must have shape ({legs},), got {in_contact.shape}")
        self.up_world = ground_update(
            self.filter_fields(),
            as_array("R_wb", R_wb, (3, 3)),
            as_array("foot_pos_base", foot_pos_base, (legs, 3)),
            in_contact,
        )
        return self.up_world

    def filter_fields(self) -> tuple:
        """The filter's memory and settings as the kernels take them (a `GroundFilter`)."""
        cfg = self.config
        return (self.contact_pos_base, self.up_world, cfg.smoothing, cfg.max_tilt_rad)

    def ground_frame(self, R_wb: np.ndarray) -> np.ndarray:
        """Rotation ``R_wg`` of the yaw-aligned ground frame: z = ground normal, x = heading."""
        return ground_frame(self.up_world, as_array("R_wb", R_wb, (3, 3)))


class GroundFilter(NamedTuple):
    """`GroundEstimator`'s memory and settings, as its kernels take them
    (`GroundEstimator.filter_fields`)."""

    contact_pos: np.ndarray  # (legs, 3) last contact position of each foot, base frame (in place)
    up_world: np.ndarray  # (3,) the filtered normal so far
    smoothing: float
    max_tilt_rad: float


@kernel
def ground_update(ground, R_wb, feet, in_contact) -> np.ndarray:
    """`GroundEstimator.update`: records contacts in place, returns the new normal."""
    ground = GroundFilter(*ground)
    contact_pos, up_world = ground.contact_pos, ground.up_world
    smoothing, max_tilt = ground.smoothing, ground.max_tilt_rad
    for leg in range(contact_pos.shape[0]):
        if in_contact[leg]:
            contact_pos[leg] = feet[leg]
    # contacts were recorded in the base frame at different times; rotate all with the
    # current attitude, which is exact on rigid ground while the feet stay put
    n = _plane_normal(contact_pos)
    norm = -math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    u0, u1, u2 = n[0] / norm, n[1] / norm, n[2] / norm
    f = np.empty(3)
    for i in range(3):
        f[i] = (1.0 - smoothing) * up_world[i] + smoothing * (
            R_wb[i, 0] * u0 + R_wb[i, 1] * u1 + R_wb[i, 2] * u2
        )
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    if norm > 0.0:
        f /= norm
    if f[2] < math.cos(max_tilt):
        horiz = max(math.sqrt(f[0] * f[0] + f[1] * f[1]), 1e-9)
        f[0], f[1], f[2] = (
            math.sin(max_tilt) * (f[0] / horiz),
            math.sin(max_tilt) * (f[1] / horiz),
            math.cos(max_tilt),
        )
    return f


@kernel
def ground_frame(up_world, R_wb) -> np.ndarray:
    """`GroundEstimator.ground_frame` of the normal ``up_world``: ``R_wg`` (3, 3)."""
    z0, z1, z2 = up_world[0], up_world[1], up_world[2]
    h0, h1, h2 = R_wb[0, 0], R_wb[1, 0], R_wb[2, 0]
    along = h0 * z0 + h1 * z1 + h2 * z2
    x0, x1, x2 = h0 - along * z0, h1 - along * z1, h2 - along * z2
    norm = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    if norm > 0.0:
        x0, x1, x2 = x0 / norm, x1 / norm, x2 / norm
    R = np.empty((3, 3))
    R[0, 0], R[1, 0], R[2, 0] = x0, x1, x2
    R[0, 1], R[1, 1], R[2, 1] = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0
    R[0, 2], R[1, 2], R[2, 2] = z0, z1, z2
    return R


@dataclass(frozen=True)
class VelocityEstimatorConfig:
    """Noise settings of the velocity Kalman filter.

    Attributes
    ----------
    process_noise_mps : velocity uncertainty added by each accelerometer prediction step (m/s).
    leg_noise_mps : measurement noise of one leg's kinematic velocity (m/s).
    window : length of the moving average applied to the filtered velocity (ticks).
    slip_gate_mps : a stance leg whose kinematic velocity differs from the accelerometer's
        prediction by more than this (m/s) is left out of the tick's measurement: its foot is
        taken to slide, not to stand (when every trusted leg differs, all of them count, the
        prediction being the likelier outlier). ``inf``: every trusted leg counts. The
        default, 5 × ``leg_noise_mps``, lowered the falls of the long-course sweep on moss,
        rock and gravel, 103 to 58 at 0.5–1.25 m/s (docs/failures.md, "The slip gate,
        steered"); stored results walked without it (``inf``) keep their keys.
    """

    process_noise_mps: float = 0.002
    leg_noise_mps: float = 0.1
    window: int = 20
    slip_gate_mps: float = field(default=0.5, metadata={KEYED_OFF: math.inf})

    def __post_init__(self):
        if not self.slip_gate_mps > 0.0:
            raise ValueError(f"slip_gate_mps must be > 0 (inf: off), got {self.slip_gate_mps}")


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
        v = np.zeros(3) if velocity_world is None else np.array(velocity_world, float)
        # the filter's whole state in one array, which the kernel updates in place:
        # velocity (3), variance, ring-buffer position, running sum (3), then the ring buffer
        window = self.config.window
        self._state = np.zeros(_RING + 3 * window)
        self._state[0:3] = v
        self._state[3] = 0.01
        self._state[_RING:] = np.tile(v, window)
        self._state[5:8] = self._state[_RING:].reshape(window, 3).sum(axis=0)
        self.filtered_world = v.copy()

    @property
    def v_world(self) -> np.ndarray:
        """The filter's velocity (world frame), before the moving average."""
        return self._state[0:3].copy()

    @property
    def variance(self) -> float:
        """The filter's variance per axis ((m/s)²)."""
        return float(self._state[3])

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
        trust = as_array("trust", trust, (None,))
        legs = trust.shape[0]
        self.filtered_world = velocity_update(
            self.filter_fields(),
            float(dt_s),
            as_array("R_wb", R_wb, (3, 3)),
            as_array("acc_base", acc_base, (3,)),
            as_array("gyro_base", gyro_base, (3,)),
            as_array("foot_pos_base", foot_pos_base, (legs, 3)),
            as_array("foot_vel_base", foot_vel_base, (legs, 3)),
            trust,
        )
        return self.filtered_world

    def filter_fields(self) -> tuple:
        """The filter's state and noise settings as the kernels take them (a `VelocityFilter`)."""
        cfg = self.config
        return (self._state, cfg.process_noise_mps, cfg.leg_noise_mps, cfg.slip_gate_mps)


_RING = 8  # where the ring buffer starts in `VelocityEstimator._state`


class VelocityFilter(NamedTuple):
    """`VelocityEstimator`'s state and settings, as its kernels take them
    (`VelocityEstimator.filter_fields`)."""

    state: np.ndarray  # velocity (3), variance, ring position, running sum (3), ring (in place)
    process_noise_mps: float
    leg_noise_mps: float
    slip_gate_mps: float


@kernel
def velocity_update(velocity, dt_s, R, acc, gyro, foot_pos, foot_vel, trust) -> np.ndarray:
    """`VelocityEstimator.update` on its state array (in place); returns the moving average."""
    velocity = VelocityFilter(*velocity)
    state, process_noise, leg_noise = velocity.state, velocity.process_noise_mps, velocity.leg_noise_mps
    v = np.empty(3)
    for i in range(3):
        g = GRAVITY_WORLD[i]
        v[i] = state[i] + (R[i, 0] * acc[0] + R[i, 1] * acc[1] + R[i, 2] * acc[2] + g) * dt_s
    variance = state[3] + process_noise * process_noise
    w0, w1, w2 = gyro[0], gyro[1], gyro[2]
    legs = trust.shape[0]
    measured = np.empty((legs, 3))  # a static foot: v = −(J q̇ + ω × p), and ω × p = −p × ω
    for leg in range(legs):
        p0, p1, p2 = foot_pos[leg, 0], foot_pos[leg, 1], foot_pos[leg, 2]
        measured[leg, 0] = -(foot_vel[leg, 0] - (p1 * w2 - p2 * w1))
        measured[leg, 1] = -(foot_vel[leg, 1] - (p2 * w0 - p0 * w2))
        measured[leg, 2] = -(foot_vel[leg, 2] - (p0 * w1 - p1 * w0))
    weight = slip_gated(trust, measured, R, v, velocity.slip_gate_mps)
    total = 0.0
    for leg in range(legs):
        total += weight[leg]
    if total > 1e-3:
        m0 = m1 = m2 = 0.0
        for leg in range(legs):
            w = weight[leg]
            if w > 0:
                m0 += w * measured[leg, 0]
                m1 += w * measured[leg, 1]
                m2 += w * measured[leg, 2]
        m0, m1, m2 = m0 / total, m1 / total, m2 / total
        r = leg_noise * leg_noise / total
        gain = variance / (variance + r)
        for i in range(3):
            v[i] = v[i] + gain * ((R[i, 0] * m0 + R[i, 1] * m1 + R[i, 2] * m2) - v[i])
        variance *= 1.0 - gain
    state[0:3] = v
    state[3] = variance
    # moving average as a running sum over a ring buffer
    k = int(state[4])
    window = (state.shape[0] - _RING) // 3
    slot = _RING + 3 * k
    filtered = np.empty(3)
    for i in range(3):
        state[5 + i] += v[i] - state[slot + i]
        state[slot + i] = v[i]
        filtered[i] = state[5 + i] / window
    state[4] = (k + 1) % window
    return filtered


@kernel
def slip_gated(trust, measured, R, predicted, gate_mps) -> np.ndarray:
    """``trust`` with 0 for each leg whose measured velocity (``measured``, base frame) lies
    over ``gate_mps`` from the ``predicted`` one (world frame); ``trust`` itself (read only,
    not copied) with the gate off or no trusted leg left."""
    if math.isinf(gate_mps):
        return trust
    gated = trust.copy()
    kept = 0.0
    for leg in range(trust.shape[0]):
        if trust[leg] > 0:
            d2 = 0.0
            for i in range(3):
                m = R[i, 0] * measured[leg, 0] + R[i, 1] * measured[leg, 1] + R[i, 2] * measured[leg, 2]
                d2 += (m - predicted[i]) * (m - predicted[i])
            if d2 > gate_mps * gate_mps:
                gated[leg] = 0.0
            else:
                kept += trust[leg]
    return gated if kept > 1e-3 else trust


STANCE_SETTLE, STANCE_RELEASE = 0.25, 0.1
"""Defaults of `stance_trust`: the shares of a stance spent landing and pushing off."""


def stance_trust(
    progress: np.ndarray, settle: float = STANCE_SETTLE, release: float = STANCE_RELEASE
) -> np.ndarray:
    """Weight of a stance foot's kinematic velocity by stance progress ``s ∈ [0, 1)``.

    Ramps from 0 to 1 over the first ``settle`` of stance (the foot is still landing) and
    back to 0 over the last ``release`` (it starts to push off).
    """
    s = np.asarray(progress, float)
    return np.array([trust_at(v, float(settle), float(release)) for v in s.reshape(-1)]).reshape(s.shape)


@kernel
def trust_at(s: float, settle: float, release: float) -> float:
    """`stance_trust` of one stance progress ``s``."""
    return min(max(min(s / settle, (1.0 - s) / release), 0.0), 1.0)
