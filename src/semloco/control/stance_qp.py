"""The stance-QP stage of a tick: the MPC's references and its problem in the ground frame.

`ReferenceIntegrators` holds the integral action on the references (base height, forward
speed) and the desired heading; `StanceQp` sets up this tick's `MpcProblem` from the estimate
and solves it with `ConvexMpc`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from semloco.control.condensing import tick_qp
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
    loaded : (4,) bool, the legs loaded now: they push where their feet are (``feet_b_m``);
        the others push at their planned landing (``landing_b_m``) once they touch down
        within the horizon.
    feet_b_m : (4, 3) measured foot positions, base frame.
    landing_b_m : (4, 3) planned landings of the swinging feet, base frame.
    gyro_radps : (3,) measured base angular velocity, base frame.
    """

    stance: np.ndarray
    loaded: np.ndarray
    feet_b_m: np.ndarray
    landing_b_m: np.ndarray
    gyro_radps: np.ndarray


class _ProblemBuffers(NamedTuple):
    """The arrays each tick's `MpcProblem` is written into (one set per `StanceQp`)."""

    x0: np.ndarray  # (13,)
    x_ref: np.ndarray  # (horizon, 13); the gravity column stays g
    foot_rel: np.ndarray  # (4, 3) pushing feet relative to the COM, ground frame
    inertia: np.ndarray  # (3, 3) locked inertia, ground frame
    gravity_dir: np.ndarray  # (3,) ground frame
    t_horizon: np.ndarray  # (horizon,) time of each step after now


class _IntegratorGains(NamedTuple):
    """`ControllerConfig`'s integral-action settings, as `_integrated` takes them."""

    height_gain: float
    height_limit_m: float
    speed_gain: float
    speed_limit_mps: float
    max_heading_error_rad: float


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
        self._gains = tuple(
            _IntegratorGains(
                config.height_integral_gain,
                config.height_integral_limit_m,
                config.speed_integral_gain,
                config.speed_integral_limit_mps,
                config.max_heading_error_rad,
            )
        )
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
        state = (self.height_offset_m, self.speed_offset_mps, self.yaw_des_rad)
        self.height_offset_m, self.speed_offset_mps, self.yaw_des_rad = _integrated(
            state, self._gains, float(dt_s), tuple(est), tuple(target)
        )


@kernel
def _clamp(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


@kernel
def _integrated(state, gains, dt_s, est, target) -> tuple[float, float, float]:
    """`ReferenceIntegrators.update`: the new height and speed offsets and desired heading
    from the old ``state`` (the same three)."""
    gains, est, target = _IntegratorGains(*gains), TickEstimate(*est), MotionTarget(*target)
    height_offset, speed_offset, yaw_des = state
    height_err = target.base_height_m - est.height_m
    height_offset = _clamp(height_offset + gains.height_gain * height_err * dt_s, gains.height_limit_m)
    yaw = yaw_of(est.R_wb)
    if target.walking:
        speed_err = target.velocity_mps[0] - est.v_ground_mps[0]
        speed_offset = _clamp(speed_offset + gains.speed_gain * speed_err * dt_s, gains.speed_limit_mps)
        # desired heading: the integral of the commanded yaw rate, never further than
        # `max_heading_error_rad` from the actual one (a push must not cause a spin back)
        err = wrap_angle(yaw_des + target.yaw_rate_radps * dt_s - yaw)
        yaw_des = yaw + _clamp(err, gains.max_heading_error_rad)
    else:
        yaw_des = yaw
    return height_offset, speed_offset, yaw_des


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
        x_ref = np.zeros((n, STATE_DIM))
        x_ref[:, 12] = GRAVITY_MPS2
        t_horizon = mpc.config.dt_s * np.arange(1, n + 1)
        self._problem = _ProblemBuffers(
            np.zeros(STATE_DIM), x_ref, np.zeros((4, 3)), np.zeros((3, 3)), np.zeros(3), t_horizon
        )
        self._kernel_args = tuple(body), tuple(self._problem)  # as `_fill_problem` takes them

    def last_problem(self, stance: np.ndarray) -> MpcProblem:
        """The problem the last `solve` set up (copies of its arrays), with its ``stance``: what
        a recorder keeps of a tick (`benchmarks/qp_solvers.py`)."""
        out = self._problem
        return MpcProblem(
            x0=out.x0.copy(),
            x_ref=out.x_ref.copy(),
            foot_pos_rel_com=out.foot_rel.copy(),
            stance=np.array(stance, copy=True),
            inertia=out.inertia.copy(),
            mass_kg=self.body.mass_kg,
            gravity_dir=out.gravity_dir.copy(),
        )

    def solve(
        self, est: TickEstimate, target: MotionTarget, refs: ReferenceIntegrators, plan: StancePlan
    ) -> MpcSolution:
        """Solve this tick's QP: track ``target`` (shifted by ``refs``) from the state ``est``."""
        body, out = self.body, self._problem
        vx_ref = target.velocity_mps[0] + (refs.speed_offset_mps if target.walking else 0.0)
        height_ref = target.base_height_m + refs.height_offset_m
        body_fields, out_fields = self._kernel_args
        mpc = self.mpc
        pattern = mpc.pattern_of(plan.stance)
        if pattern[0].n_var:  # the usual tick: the problem and its QP in one compiled call
            _fill_problem_and_qp(
                tuple(est), tuple(plan), body_fields, refs.yaw_des_rad, target.yaw_rate_radps, vx_ref,
                height_ref, out_fields, tuple(mpc.tick_qp(pattern, body.mass_kg)),
            )  # fmt: skip
            return mpc.solve_written(pattern)
        _fill_problem(
            tuple(est), tuple(plan), body_fields, refs.yaw_des_rad, target.yaw_rate_radps, vx_ref, height_ref,
            out_fields,
        )  # fmt: skip
        return mpc.solve(
            MpcProblem(
                x0=out.x0,
                x_ref=out.x_ref,
                foot_pos_rel_com=out.foot_rel,
                stance=plan.stance,
                inertia=out.inertia,
                mass_kg=body.mass_kg,
                gravity_dir=out.gravity_dir,
            )
        )


@kernel
def _fill_problem_and_qp(est, plan, body, yaw_des, yaw_rate, vx_ref, height_ref, out, qp) -> None:
    """`_fill_problem`, then the QP of the problem (`condensing.tick_qp`, ``qp`` a `TickQp`)."""
    _fill_problem(est, plan, body, yaw_des, yaw_rate, vx_ref, height_ref, out)
    p, body = _ProblemBuffers(*out), LockedBody(*body)
    tick_qp(qp, p.gravity_dir, p.foot_rel, p.inertia, body.mass_kg, p.x0, p.x_ref)


@kernel
def _fill_problem(est, plan, body, yaw_des, yaw_rate, vx_ref, height_ref, out) -> None:
    """This tick's `MpcProblem` arrays into ``out``, all in the ground frame: the state
    ``x0``, the references (heading and position advance at the commanded rates), the
    pushing feet relative to the COM, the locked inertia and the gravity direction."""
    est, plan, body, out = TickEstimate(*est), StancePlan(*plan), LockedBody(*body), _ProblemBuffers(*out)
    R_gb, x0, x_ref = est.R_gb, out.x0, out.x_ref
    x0[:] = 0.0
    x0[0:2] = matrix_to_rpy(R_gb)[0:2]
    # heading error (the frame's yaw is the robot's)
    x0[2] = wrap_angle(yaw_of(est.R_wb) - yaw_des)
    x0[5] = est.height_m
    gyro = plan.gyro_radps
    for i in range(3):
        x0[6 + i] = R_gb[i, 0] * gyro[0] + R_gb[i, 1] * gyro[1] + R_gb[i, 2] * gyro[2]
        x0[9 + i] = est.v_ground_mps[i]
        out.gravity_dir[i] = -est.R_wg[2, i]
    x0[12] = GRAVITY_MPS2
    for k in range(x_ref.shape[0]):
        t = out.t_horizon[k]
        x_ref[k, 2], x_ref[k, 3], x_ref[k, 5] = yaw_rate * t, vx_ref * t, height_ref
        x_ref[k, 8], x_ref[k, 9] = yaw_rate, vx_ref
    com = body.com_b_m
    for leg in range(out.foot_rel.shape[0]):
        foot = plan.feet_b_m[leg] if plan.loaded[leg] else plan.landing_b_m[leg]
        r0, r1, r2 = foot[0] - com[0], foot[1] - com[1], foot[2] - com[2]
        for i in range(3):
            out.foot_rel[leg, i] = r0 * R_gb[i, 0] + r1 * R_gb[i, 1] + r2 * R_gb[i, 2]
    inertia_b, rotated = body.inertia_b_kgm2, np.empty((3, 3))  # R I
    for i in range(3):
        for j in range(3):
            rotated[i, j] = (
                R_gb[i, 0] * inertia_b[0, j] + R_gb[i, 1] * inertia_b[1, j] + R_gb[i, 2] * inertia_b[2, j]
            )
    for i in range(3):  # R I Rᵀ
        for j in range(3):
            out.inertia[i, j] = (
                rotated[i, 0] * R_gb[j, 0] + rotated[i, 1] * R_gb[j, 1] + rotated[i, 2] * R_gb[j, 2]
            )
