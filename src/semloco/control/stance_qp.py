"""The stance-QP stage of a tick: the MPC's references and its problem in the ground frame.

`ReferenceIntegrators` holds the integral action on the references (base height, forward
speed) and the desired heading; `StanceQp` sets up this tick's `MpcProblem` from the estimate
and solves it with `ConvexMpc`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from semloco.control.controller_config import ControllerConfig
from semloco.control.geometry import matrix_to_rpy, wrap_angle, yaw_of
from semloco.control.mpc import GRAVITY_MPS2, STATE_DIM, ConvexMpc, MpcProblem, MpcSolution
from semloco.control.stages import MotionTarget, TickEstimate
from semloco.jit import kernel


class LockedBody(NamedTuple):
    """The single rigid body the MPC models: the robot with its joints locked at standing.

    Attributes
    ----------
    mass_kg : total mass.
    inertia_b_kgm2 : (3, 3) inertia about the COM, base frame.
    com_b_m : (3,) COM position, base frame.
    """

    mass_kg: float
    inertia_b_kgm2: np.ndarray
    com_b_m: np.ndarray


class StancePlan(NamedTuple):
    """Which legs may push over the horizon, and from where.

    Attributes
    ----------
    stance : (horizon, 4) bool, which legs may push at each step (row 0 = now).
    feet_b_m : (4, 3) where each foot pushes: loaded feet where they are, swinging ones at
        their planned landing (they push there once they touch down within the horizon).
    gyro_radps : (3,) measured base angular velocity, base frame.
    """

    stance: np.ndarray
    feet_b_m: np.ndarray
    gyro_radps: np.ndarray


def _clamp(value: float, limit: float) -> float:
    return min(max(float(value), -limit), limit)


class ReferenceIntegrators:
    """Integral action on the MPC's references, and the desired heading.

    The MPC's model has no touchdown impacts (which lift the trunk) nor joint friction and foot
    scuffing (which drag it), so the height and forward-speed references are shifted by
    clamped integrals of their errors (`ControllerConfig.height_integral_gain` and following).

    Attributes
    ----------
    height_offset_m, speed_offset_mps : the integrals, added to the references.
    yaw_des_rad : desired heading: the integral of the commanded yaw rate.
    """

    def __init__(self, config: ControllerConfig):
        self.config = config
        self.height_offset_m = 0.0
        self.speed_offset_mps = 0.0
        self.yaw_des_rad = 0.0

    def reset(self) -> None:
        """Forget both integrals (the heading is set when walking starts)."""
        self.height_offset_m = 0.0
        self.speed_offset_mps = 0.0

    def start_walking(self, R_wb: np.ndarray) -> None:
        """Forget the speed integral and aim at the present heading."""
        self.speed_offset_mps = 0.0
        self.yaw_des_rad = yaw_of(R_wb)

    def update(self, dt_s: float, est: TickEstimate, target: MotionTarget) -> None:
        """Integrate this tick's errors."""
        cfg = self.config
        height_err = target.base_height_m - est.height_m
        height = self.height_offset_m + cfg.height_integral_gain * height_err * dt_s
        self.height_offset_m = _clamp(height, cfg.height_integral_limit_m)
        if target.walking:
            speed_err = target.velocity_mps[0] - est.v_ground_mps[0]
            speed = self.speed_offset_mps + cfg.speed_integral_gain * speed_err * dt_s
            self.speed_offset_mps = _clamp(speed, cfg.speed_integral_limit_mps)
            # desired heading: the integral of the commanded yaw rate, never further than
            # `max_heading_error_rad` from the actual one (a push must not cause a spin back)
            yaw = yaw_of(est.R_wb)
            err = wrap_angle(self.yaw_des_rad + target.yaw_rate_radps * dt_s - yaw)
            self.yaw_des_rad = yaw + _clamp(err, cfg.max_heading_error_rad)
        else:
            self.yaw_des_rad = yaw_of(est.R_wb)


class StanceQp:
    """Sets up each tick's MPC problem in the yaw-aligned ground frame and solves it.

    Parameters
    ----------
    mpc : the solver (its horizon sets the reference trajectory's length).
    body : the locked body the MPC models.
    """

    def __init__(self, mpc: ConvexMpc, body: LockedBody):
        self.mpc = mpc
        self.body = body
        n = mpc.config.horizon_steps
        self._t_horizon = mpc.config.dt_s * np.arange(1, n + 1)
        self._x_ref = np.zeros((n, STATE_DIM))
        self._x_ref[:, 12] = GRAVITY_MPS2

    def solve(
        self, est: TickEstimate, target: MotionTarget, refs: ReferenceIntegrators, plan: StancePlan
    ) -> MpcSolution:
        """Solve this tick's QP: track ``target`` (shifted by ``refs``) from the state ``est``."""
        body = self.body
        x0, foot_rel, inertia = _ground_frame_inputs(
            est.R_gb, est.R_wb, refs.yaw_des_rad, est.height_m, plan.gyro_radps, est.v_ground_mps,
            plan.feet_b_m, body.com_b_m, body.inertia_b_kgm2,
        )  # fmt: skip
        yaw_rate = target.yaw_rate_radps
        vx_ref = target.velocity_mps[0] + (refs.speed_offset_mps if target.walking else 0.0)
        x_ref = self._x_ref
        x_ref[:, 2] = yaw_rate * self._t_horizon
        x_ref[:, 3] = vx_ref * self._t_horizon
        x_ref[:, 5] = target.base_height_m + refs.height_offset_m
        x_ref[:, 8] = yaw_rate
        x_ref[:, 9] = vx_ref
        return self.mpc.solve(
            MpcProblem(
                x0=x0,
                x_ref=x_ref,
                foot_pos_rel_com=foot_rel,
                stance=plan.stance,
                inertia=inertia,
                mass_kg=body.mass_kg,
                gravity_dir=-est.R_wg[2],
            )
        )


@kernel
def _ground_frame_inputs(R_gb, R_wb, yaw_des, height, gyro, v_ground, feet, com, inertia_b):
    """The MPC state ``x0`` (13,), the feet relative to the COM (4, 3) and the locked inertia,
    all in the ground frame."""
    x0 = np.zeros(STATE_DIM)
    x0[0:2] = matrix_to_rpy(R_gb)[0:2]
    # heading error (the frame's yaw is the robot's)
    x0[2] = wrap_angle(yaw_of(R_wb) - yaw_des)
    x0[5] = height
    for i in range(3):
        x0[6 + i] = R_gb[i, 0] * gyro[0] + R_gb[i, 1] * gyro[1] + R_gb[i, 2] * gyro[2]
        x0[9 + i] = v_ground[i]
    x0[12] = GRAVITY_MPS2
    foot_rel = np.empty((feet.shape[0], 3))
    for leg in range(feet.shape[0]):
        r0, r1, r2 = feet[leg, 0] - com[0], feet[leg, 1] - com[1], feet[leg, 2] - com[2]
        for i in range(3):
            foot_rel[leg, i] = r0 * R_gb[i, 0] + r1 * R_gb[i, 1] + r2 * R_gb[i, 2]
    rotated = np.zeros((3, 3))  # R I
    for i in range(3):
        for j in range(3):
            rotated[i, j] = (
                R_gb[i, 0] * inertia_b[0, j] + R_gb[i, 1] * inertia_b[1, j] + R_gb[i, 2] * inertia_b[2, j]
            )
    inertia = np.empty((3, 3))  # R I Rᵀ
    for i in range(3):
        for j in range(3):
            inertia[i, j] = (
                rotated[i, 0] * R_gb[j, 0] + rotated[i, 1] * R_gb[j, 1] + rotated[i, 2] * R_gb[j, 2]
            )
    return x0, foot_rel, inertia
