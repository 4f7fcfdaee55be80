"""State estimation from what the A1 measures: base velocity and ground orientation.

`GroundEstimator` and `VelocityEstimator` are the filters; `StateEstimator` is the estimate
stage of a controller tick, which feeds them from the tick's measurement and schedule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semloco.control.gait import LegMode
from semloco.control.geometry import cross, cross_rows, normalized
from semloco.control.stages import Schedule, Sensed, TickEstimate
from semloco.robot.a1 import NUM_LEGS

GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])


def fit_ground_normal(contact_pos_base: np.ndarray) -> tuple[np.ndarray, float]:
    """Ground plane from the last contact positions of the feet (paper App. A).

    Solves ``min_n ‖[p₁ … p₄]ᵀ n − 1‖²`` by least squares; the plane is ``nᵀp = 1``.

    Returns
    -------
    up : (3,) unit normal pointing away from the ground (towards the base), base frame.
    height_m : distance of the base-frame origin from the plane.
    """
    P = contact_pos_base
    # normal equations of the 4×3 least-squares problem (PᵀP is well conditioned: the feet
    # span a plane that does not pass through the base)
    n = np.linalg.solve(P.T @ P, P.sum(axis=0))
    norm = math.sqrt(float(n @ n))
    # the origin (base) is on the side nᵀp < 1, i.e. the normal n points from the base to the ground
    return -n / norm, 1.0 / norm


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
        self.contact_pos_base[in_contact] = foot_pos_base[in_contact]
        # contacts were recorded in the base frame at different times; rotate all with the
        # current attitude, which is exact on rigid ground while the feet stay put
        up_base, _ = fit_ground_normal(self.contact_pos_base)
        up = R_wb @ up_base
        a = self.config.smoothing
        filtered = normalized((1.0 - a) * self.up_world + a * up)
        if filtered[2] < math.cos(self.config.max_tilt_rad):
            horiz = filtered[:2] / max(math.hypot(filtered[0], filtered[1]), 1e-9)
            filtered = np.array(
                [*(np.sin(self.config.max_tilt_rad) * horiz), np.cos(self.config.max_tilt_rad)]
            )
        self.up_world = filtered
        return filtered

    def ground_frame(self, R_wb: np.ndarray) -> np.ndarray:
        """Rotation ``R_wg`` of the yaw-aligned ground frame: z = ground normal, x = heading."""
        z = self.up_world
        heading = R_wb[:, 0]
        x = normalized(heading - (heading @ z) * z)
        return np.column_stack([x, cross(z, x), z])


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
        cfg = self.config
        self.v_world = self.v_world + (R_wb @ acc_base + GRAVITY_WORLD) * dt_s
        self.variance += cfg.process_noise_mps**2
        total = float(trust.sum())
        if total > 1e-3:
            legs = trust > 0
            leg_v = -(foot_vel_base[legs] - cross_rows(foot_pos_base[legs], gyro_base))
            z = R_wb @ (trust[legs] @ leg_v / total)
            r = cfg.leg_noise_mps**2 / total
            gain = self.variance / (self.variance + r)
            self.v_world = self.v_world + gain * (z - self.v_world)
            self.variance *= 1.0 - gain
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
        dq_legs = state.dq.reshape(NUM_LEGS, 3)
        twist = np.einsum("lij,lj->li", sensed.foot_jacobians6_b, dq_legs)  # (v, ω) per foot
        omega_foot = state.gyro_radps + twist[:, 3:]
        contact_vel = twist[:, :3] - cross_rows(omega_foot, self.foot_radius_m * up_b)
        v_world = self.velocity.update(dt_s, R_wb, state.acc_mps2, state.gyro_radps, feet, contact_vel, trust)
        heights = feet @ up_b
        height = self.foot_radius_m - float(heights[support].mean() if support.any() else heights.mean())
        return TickEstimate(
            R_wb=R_wb,
            R_wg=R_wg,
            R_gb=R_wg.T @ R_wb,
            up_world=up_world,
            up_b=up_b,
            gravity_b=-R_wb[2],
            height_m=height,
            v_world_mps=v_world,
            v_base_mps=R_bw @ v_world,
            v_ground_mps=R_wg.T @ v_world,
        )


_STANCE = int(LegMode.STANCE)
