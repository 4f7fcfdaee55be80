"""`LocomotionController`: skill in, motor command out, at 400 Hz, simulator-agnostic.

One tick (paper App. A): advance the trot scheduler; estimate base velocity and the ground
plane from the IMU, encoders and foot sensors; swing legs track a lift-off → apex → Raibert
landing curve through IK and joint PD; stance legs get the convex MPC's forces through the
Jacobian transpose plus an impedance term that holds each foot where a non-slipping foot
would be. Stand-up, sit-down and damping behaviours share the same `step`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from semloco.control.estimation import (
    GroundEstimator,
    GroundEstimatorConfig,
    VelocityEstimator,
    VelocityEstimatorConfig,
    stance_trust,
)
from semloco.control.gait import LegMode, SchedulerConfig, Skill, TrotScheduler
from semloco.control.geometry import cross_rows, matrix_to_rpy, quat_to_matrix, yaw_cross
from semloco.control.kinematics import A1Kinematics
from semloco.control.mpc import GRAVITY_MPS2, ConvexMpc, MpcConfig, MpcProblem, MpcSolution
from semloco.control.swing import raibert_landing, swing_point
from semloco.robot import a1
from semloco.robot.types import MotorCommand, RobotState


class ControllerMode(Enum):
    """What the controller is doing."""

    DAMPING = "damping"  # all motors damped, no torque: the safe state
    STAND_UP = "stand_up"  # joint-space blend from the measured pose to the standing pose
    STAND = "stand"  # four-leg balance through the MPC
    WALK = "walk"  # trotting under a skill
    SIT_DOWN = "sit_down"  # joint-space blend to the folded pose, then damping


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and settings of `LocomotionController` (each with where it comes from).

    Attributes
    ----------
    control_dt_s : nominal control period (0.0025 s, paper).
    swing_kp, swing_kd : swing-leg joint PD. The authors used kp 100, kd 1–2; the A1 model's
        joint damping (2 Nm·s/rad) makes that lag ~15 ms behind the swing curve, so stiffer.
    stance_kp, stance_kd : stance impedance term (authors: kp 20, kd 1).
    raibert_feedback_gain : gain on √(h/g)(v − v̄) in the landing position (capture-point
        feedback; 1 is the classic Raibert choice).
    foot_radius_m : foot sphere radius (A1: 0.02 m), between foot centre and ground.
    touchdown_depth_m : how far below the estimated ground the swing curve ends.
    swing_vertical_speed_mps : speed at which a swing foot leaves and meets the ground.
    lost_contact_reach_mps, lost_contact_reach_max_m : how fast and how far a foot that
        found no ground keeps reaching down.
    stand_kp, stand_kd : joint PD of the stand-up / sit-down blends.
    damping_kd : joint damping of the damping behaviour.
    max_tick_dt_s : longest control period taken from timestamps (a stalled clock is clipped).
    height_integral_gain, height_integral_limit_m : integral action on the base height: the
        MPC's model has no touchdown impacts, which lift the trunk a few cm on average; the
        integrator shifts its height reference to cancel that (1/s, clamp).
    speed_integral_gain, speed_integral_limit_mps : the same for forward speed, against the
        drag of joint friction and foot scuffing the MPC does not model (1/s, clamp).
    max_heading_error_rad : the desired heading (integrated yaw-rate command) is kept within
        this of the measured heading.
    leg_gravity_compensation : add the leg links' own gravity torques (Pinocchio) to every
        command, so stance forces and swing curves are not eaten by the legs' weight.
    joint_damping_compensation : fraction of the description's passive joint damping that is
        cancelled by feed-forward torque (0 turns it off).
    limit_blas_threads : pin BLAS to one thread in this process (small matrices are much
        slower with several threads; see docs/controller.md).
    """

    control_dt_s: float = 0.0025
    swing_kp: float = 200.0
    swing_kd: float = 3.0
    stance_kp: float = 20.0
    stance_kd: float = 1.0
    raibert_feedback_gain: float = 1.0
    foot_radius_m: float = 0.02
    touchdown_depth_m: float = 0.01
    swing_vertical_speed_mps: float = 0.5
    lost_contact_reach_mps: float = 0.4
    lost_contact_reach_max_m: float = 0.06
    stand_kp: float = 100.0
    stand_kd: float = 3.0
    damping_kd: float = 5.0
    max_tick_dt_s: float = 0.01
    height_integral_gain: float = 2.0
    height_integral_limit_m: float = 0.05
    speed_integral_gain: float = 1.0
    speed_integral_limit_mps: float = 0.3
    max_heading_error_rad: float = 0.3
    leg_gravity_compensation: bool = True
    joint_damping_compensation: float = 1.0
    limit_blas_threads: bool = True
    mpc: MpcConfig = field(default_factory=MpcConfig)
    scheduler: SchedulerConfig = field(default_factory=SchedulerConfig)
    ground: GroundEstimatorConfig = field(default_factory=GroundEstimatorConfig)
    velocity: VelocityEstimatorConfig = field(default_factory=VelocityEstimatorConfig)

    def __post_init__(self):
        for name in ("control_dt_s", "swing_kp", "stance_kp", "stand_kp", "max_tick_dt_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ControllerConfig.{name} must be positive, got {value}")


@dataclass
class ControllerDiagnostics:
    """What the last tick computed, for logging and tests (never read back by control)."""

    mode: ControllerMode = ControllerMode.DAMPING
    leg_modes: np.ndarray = field(default_factory=lambda: np.full(a1.NUM_LEGS, LegMode.STANCE))
    velocity_world_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_ground_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ground_up_world: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    height_m: float = 0.0
    mpc: MpcSolution | None = None


class LocomotionController:
    """The A1 locomotion controller.

    Parameters
    ----------
    config : gains and settings.
    model_path : the A1 description Pinocchio reads (default: the shipped MJCF).

    Examples
    --------
    >>> ctrl = LocomotionController()
    >>> ctrl.reset(robot.read_state(), standing=True)
    >>> cmd = ctrl.step(robot.read_state(), GaitSelector().skill(1.0))
    """

    def __init__(self, config: ControllerConfig | None = None, model_path: Path | str | None = None):
        self.config = cfg = config or ControllerConfig()
        if cfg.limit_blas_threads:
            # tiny dense matrices: BLAS threads only add synchronisation (~20× slower here)
            threadpool_limits(limits=1)  # BLAS and OpenMP (ProxQP): also makes runs bit-reproducible
        self.kin = A1Kinematics(model_path)
        self.mpc = ConvexMpc(cfg.mpc)
        self.scheduler = TrotScheduler(cfg.scheduler)
        self.ground = GroundEstimator(cfg.ground)
        self.velocity = VelocityEstimator(cfg.velocity)
        inertia, self._com_base = self.kin.composite_inertia(a1.STAND_POSE_RAD)
        self._inertia_base = inertia
        self.mass_kg = self.kin.total_mass_kg
        self._hip_neutral = np.array(
            [leg.hip_pos + np.array([0.0, leg.hip_offset_y, 0.0]) for leg in self.kin.legs]
        )
        self.diagnostics = ControllerDiagnostics()
        self.mode = ControllerMode.DAMPING
        self._t_prev: float | None = None
        self._lift_off = np.zeros((a1.NUM_LEGS, 3))
        self._landing = np.zeros((a1.NUM_LEGS, 3))
        self._p_ref = np.zeros((a1.NUM_LEGS, 3))
        self._lost_since = np.zeros(a1.NUM_LEGS)
        self._prev_modes = np.full(a1.NUM_LEGS, LegMode.STANCE)
        self._blend_from = a1.STAND_POSE_RAD.copy()
        self._blend_to = a1.STAND_POSE_RAD.copy()
        self._blend_t = 0.0
        self._blend_duration = 1.0
        self._height_offset = 0.0
        self._speed_offset = 0.0
        self._last_gyro = np.zeros(3)
        self._yaw_des = 0.0
        n = cfg.mpc.horizon_steps
        self._t_horizon = cfg.mpc.dt_s * np.arange(1, n + 1)
        self._x_ref = np.zeros((n, 13))
        self._x_ref[:, 12] = GRAVITY_MPS2
        self.stand_height_m = 0.27
        """Trunk height the four-leg balance holds (m)."""

    # --- behaviours ---------------------------------------------------------------------
    def reset(self, state: RobotState, standing: bool = False, phase_rad: float = 0.0) -> None:
        """Start from a measured state: standing (balance at once) or limp (damping)."""
        _check_state(state)
        feet, _ = self.kin.update(state.q)
        self.ground.reset(feet)
        self.velocity.reset()
        self.scheduler.reset(phase_rad)
        self.mpc.reset()
        self._lost_since[:] = 0.0
        self._lift_off[:] = feet
        self._landing[:] = feet
        self._p_ref[:] = feet
        self._prev_modes[:] = LegMode.STANCE
        self._t_prev = state.t_s
        self._height_offset = 0.0
        self._speed_offset = 0.0
        self.mode = ControllerMode.STAND if standing else ControllerMode.DAMPING

    def stand_up(self, q_now: np.ndarray, duration_s: float = 1.0) -> None:
        """Blend from the measured pose ``q_now`` to the standing pose, then balance."""
        self._start_blend(q_now, a1.STAND_POSE_RAD, duration_s, ControllerMode.STAND_UP)

    def sit_down(self, q_now: np.ndarray, duration_s: float = 1.5) -> None:
        """Blend to the folded pose, then switch to damping."""
        self._start_blend(q_now, a1.LIE_POSE_RAD, duration_s, ControllerMode.SIT_DOWN)

    def damp(self) -> None:
        """Switch to damping at once (every motor: no torque, joint damping only)."""
        self.mode = ControllerMode.DAMPING

    def _start_blend(self, q_now, q_goal, duration_s, mode) -> None:
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ValueError(f"blend duration must be positive, got {duration_s}")
        self._blend_from = np.array(q_now, float)
        self._blend_to = np.array(q_goal, float)
        self._blend_t = 0.0
        self._blend_duration = float(duration_s)
        self.mode = mode

    # --- the tick -------------------------------------------------------------------------
    def step(self, state: RobotState, skill: Skill | None = None) -> MotorCommand:
        """One control tick: the motor command for ``state`` under ``skill``.

        With a skill the controller trots (from `ControllerMode.STAND` it starts walking);
        with ``None`` it balances on four legs. In the blend and damping behaviours the skill
        is ignored.
        """
        _check_state(state)
        self._last_gyro = state.gyro_radps
        if skill is not None and not isinstance(skill, Skill):
            raise TypeError(f"skill must be a semloco Skill or None, got {type(skill).__name__}")
        cfg = self.config
        dt = cfg.control_dt_s if self._t_prev is None else state.t_s - self._t_prev
        dt = min(max(dt, 0.0), cfg.max_tick_dt_s) or cfg.control_dt_s
        self._t_prev = state.t_s
        self.diagnostics.mode = self.mode
        if self.mode is ControllerMode.DAMPING:
            return MotorCommand.damping(cfg.damping_kd)
        if self.mode in (ControllerMode.STAND_UP, ControllerMode.SIT_DOWN):
            return self._blend_step(dt, state)
        if skill is not None and self.mode is ControllerMode.STAND:
            self.scheduler.reset(0.0)
            self._prev_modes[:] = LegMode.STANCE
            self._speed_offset = 0.0
            self._yaw_des = _yaw_of(quat_to_matrix(state.quat_wxyz))
            self.mode = ControllerMode.WALK
        elif skill is None and self.mode is ControllerMode.WALK:
            self.mode = ControllerMode.STAND
        return self._locomotion_step(dt, state, skill)

    def _blend_step(self, dt: float, state: RobotState) -> MotorCommand:
        cfg = self.config
        self._blend_t += dt
        s = min(self._blend_t / self._blend_duration, 1.0)
        w = 0.5 - 0.5 * math.cos(math.pi * s)
        q_des = self._blend_from + w * (self._blend_to - self._blend_from)
        n = a1.NUM_JOINTS
        cmd = MotorCommand(
            q_des=q_des,
            dq_des=np.zeros(n),
            kp=np.full(n, cfg.stand_kp),
            kd=np.full(n, cfg.stand_kd),
            tau_ff=np.zeros(n),
        )
        if s >= 1.0:
            if self.mode is ControllerMode.STAND_UP:
                self.reset(state, standing=True)
            else:
                self.mode = ControllerMode.DAMPING
        return cmd

    def _locomotion_step(self, dt: float, state: RobotState, skill: Skill | None) -> MotorCommand:
        cfg = self.config
        walking = skill is not None
        R_wb = quat_to_matrix(state.quat_wxyz)
        feet, jac = self.kin.update(state.q)
        dq_legs = state.dq.reshape(a1.NUM_LEGS, 3)
        contact = state.foot_force_n > cfg.scheduler.contact_force_n

        if walking:
            modes = self.scheduler.update(dt, skill.gait.stepping_frequency_hz, contact)
            v_des = np.array([skill.forward_speed_mps, 0.0, 0.0])
            yaw_rate = skill.yaw_rate_radps
            height_des = skill.gait.base_height_m
            frequency = skill.gait.stepping_frequency_hz
        else:
            modes = np.full(a1.NUM_LEGS, _STANCE)
            v_des = np.zeros(3)
            yaw_rate = 0.0
            height_des = self.stand_height_m
            frequency = 1.0
        loaded = (modes == _STANCE) | (modes == _EARLY)
        self._track_events(dt, modes, loaded, feet)

        est = self._estimate(dt, state, R_wb, feet, dq_legs, modes, loaded & contact, walking)
        self._update_integrators(dt, est, v_des[0], yaw_rate, height_des, walking)

        # --- foot targets: swing curve, reaching down, or the stance reference ---
        target = np.empty((a1.NUM_LEGS, 3))
        target_vel = np.empty((a1.NUM_LEGS, 3))
        stance_duration = 0.5 / frequency
        progress = self.scheduler.progress()
        airborne = ~loaded
        if airborne.any():
            neutral = self._hip_neutral[airborne] + (height_des - cfg.foot_radius_m) * est.gravity_b
            landing = raibert_landing(
                neutral, est.v_base, v_des, yaw_rate, stance_duration, height_des, cfg.raibert_feedback_gain
            )
            # onto the ground plane, a little below it so the foot lands firmly in time
            plane = est.height_m - cfg.foot_radius_m + cfg.touchdown_depth_m
            landing += np.outer(-plane - landing @ est.up_b, est.up_b)
            swinging = modes[airborne] == _SWING
            legs = np.flatnonzero(airborne)
            swing_legs, lost_legs = legs[swinging], legs[~swinging]
            self._landing[swing_legs] = landing[swinging]
            ground_vel = -(v_des + yaw_cross(yaw_rate, landing[swinging]))
            for k, leg in enumerate(swing_legs):
                target[leg], target_vel[leg] = swing_point(
                    self._lift_off[leg],
                    self._landing[leg],
                    skill.gait.swing_height_m,
                    est.up_b,
                    progress[leg],
                    stance_duration,
                    ground_vel[k],
                    cfg.swing_vertical_speed_mps,
                )
            if lost_legs.size:  # LOST_CONTACT: keep reaching down below the planned landing
                reach = np.minimum(
                    cfg.lost_contact_reach_mps * self._lost_since[lost_legs], cfg.lost_contact_reach_max_m
                )
                target[lost_legs] = self._landing[lost_legs] - np.outer(reach, est.up_b)
                target_vel[lost_legs] = -cfg.lost_contact_reach_mps * est.up_b
        # stance reference: where a non-slipping foot would be, p_ref ← p_ref − v̄ Δt, along the
        # ground only (the height belongs to the MPC)
        up = est.up_b
        ref_vel = -(v_des + yaw_cross(yaw_rate, self._p_ref))
        ref_vel -= np.outer(ref_vel @ up, up)
        p_ref = self._p_ref + ref_vel * dt
        p_ref += np.outer((feet - p_ref) @ up, up)
        self._p_ref[loaded] = p_ref[loaded]
        target[loaded] = p_ref[loaded]
        target_vel[loaded] = ref_vel[loaded]

        solution = self._solve_mpc(est, feet, loaded, v_des[0], yaw_rate, height_des, frequency, walking)
        forces_b = solution.forces @ est.R_gb  # rows: R_gbᵀ f

        # --- assemble the command ---
        q_des = self.kin.ik_all(target)
        dq_des = _solve_legs(jac, target_vel).reshape(-1)
        loaded_j = np.repeat(loaded, 3)
        # the foot pushes the ground with −f, so τ = Jᵀ(−f); swing legs have f = 0
        tau_ff = -np.einsum("lji,lj->li", jac, forces_b).reshape(-1)
        if cfg.leg_gravity_compensation:
            tau_ff += self.kin.leg_gravity_torques(state.q, R_wb)
        # cancel the description's passive joint damping: measured velocity in stance (it would
        # otherwise brake the trunk and lift it), planned velocity in swing
        tau_ff += (
            cfg.joint_damping_compensation * self.kin.joint_damping * np.where(loaded_j, state.dq, dq_des)
        )
        kp = np.where(loaded_j, cfg.stance_kp, cfg.swing_kp)
        kd = np.where(loaded_j, cfg.stance_kd, cfg.swing_kd)

        d = self.diagnostics
        d.mode, d.leg_modes, d.mpc, d.height_m = self.mode, modes, solution, est.height_m
        d.velocity_world_mps, d.velocity_ground_mps, d.ground_up_world = (
            est.v_world,
            est.v_ground,
            est.up_world,
        )
        return MotorCommand(q_des=q_des, dq_des=dq_des, kp=kp, kd=kd, tau_ff=tau_ff)

    def _track_events(self, dt: float, modes: np.ndarray, loaded: np.ndarray, feet: np.ndarray) -> None:
        """Record lift-off positions, reset stance references at touchdown, time lost contact."""
        prev = self._prev_modes
        was_loaded = (prev == _STANCE) | (prev == _EARLY)
        lifted = ~loaded & was_loaded & (modes == _SWING)
        touched = loaded & ~was_loaded
        self._lift_off[lifted] = feet[lifted]
        self._p_ref[touched] = feet[touched]
        lost = modes == _LOST
        self._lost_since[lost & (prev != _LOST)] = 0.0
        self._lost_since[lost] += dt
        self._prev_modes = modes

    def _estimate(self, dt, state, R_wb, feet, dq_legs, modes, support, walking) -> _Estimate:
        """Ground plane and velocity (Kalman filter) from measured contacts only."""
        cfg = self.config
        up_world = self.ground.update(R_wb, feet, support)
        R_wg = self.ground.ground_frame(R_wb)
        R_bw = R_wb.T
        up_b = R_bw @ up_world
        if walking:
            trust = np.where(support & (modes == _STANCE), stance_trust(self.scheduler.progress()), 0.0)
        else:
            trust = support.astype(float)
        # a rolling foot sphere's centre moves although its contact point does not:
        # v_contact = v_centre + ω_foot × (−r·up), so take the rolling part out
        twist = np.einsum("lij,lj->li", self.kin.foot_jacobians6, dq_legs)  # (v, ω) per foot
        omega_foot = state.gyro_radps + twist[:, 3:]
        contact_vel = twist[:, :3] - cross_rows(omega_foot, cfg.foot_radius_m * up_b)
        v_world = self.velocity.update(dt, R_wb, state.acc_mps2, state.gyro_radps, feet, contact_vel, trust)
        heights = feet @ up_b
        height = cfg.foot_radius_m - float(heights[support].mean() if support.any() else heights.mean())
        return _Estimate(
            R_wb=R_wb,
            R_wg=R_wg,
            R_gb=R_wg.T @ R_wb,
            up_world=up_world,
            up_b=up_b,
            gravity_b=-R_wb[2],
            height_m=height,
            v_world=v_world,
            v_base=R_bw @ v_world,
            v_ground=R_wg.T @ v_world,
        )

    def _update_integrators(self, dt, est: _Estimate, speed_des, yaw_rate, height_des, walking) -> None:
        cfg = self.config
        height = self._height_offset + cfg.height_integral_gain * (height_des - est.height_m) * dt
        self._height_offset = _clamp(height, cfg.height_integral_limit_m)
        if walking:
            speed = self._speed_offset + cfg.speed_integral_gain * (speed_des - est.v_ground[0]) * dt
            self._speed_offset = _clamp(speed, cfg.speed_integral_limit_mps)
            # desired heading: the integral of the commanded yaw rate, never further than
            # `max_heading_error_rad` from the actual one (a push must not cause a spin back)
            yaw = _yaw_of(est.R_wb)
            err = _wrap(self._yaw_des + yaw_rate * dt - yaw)
            self._yaw_des = yaw + _clamp(err, cfg.max_heading_error_rad)
        else:
            self._yaw_des = _yaw_of(est.R_wb)

    def _solve_mpc(
        self, est: _Estimate, feet, loaded, speed_des, yaw_rate, height_des, frequency, walking
    ) -> MpcSolution:
        """Set up this tick's MPC problem in the yaw-aligned ground frame and solve it."""
        mpc_cfg = self.config.mpc
        n = mpc_cfg.horizon_steps
        if walking:
            stance = self.scheduler.predicted_stance(mpc_cfg.dt_s, n, frequency)
        else:
            stance = np.ones((n, a1.NUM_LEGS), bool)
        # swinging legs push at their planned landing once they touch down within the horizon
        planned = np.where(loaded[:, None], feet, self._landing)
        R_gb = est.R_gb
        x0 = np.zeros(13)
        x0[0:2] = matrix_to_rpy(R_gb)[0:2]
        x0[2] = _wrap(_yaw_of(est.R_wb) - self._yaw_des)  # heading error (the frame's yaw is the robot's)
        x0[5] = est.height_m
        x0[6:9] = R_gb @ self._last_gyro
        x0[9:12] = est.v_ground
        x0[12] = GRAVITY_MPS2
        vx_ref = speed_des + (self._speed_offset if walking else 0.0)
        x_ref = self._x_ref
        x_ref[:, 2] = yaw_rate * self._t_horizon
        x_ref[:, 3] = vx_ref * self._t_horizon
        x_ref[:, 5] = height_des + self._height_offset
        x_ref[:, 8] = yaw_rate
        x_ref[:, 9] = vx_ref
        return self.mpc.solve(
            MpcProblem(
                x0=x0,
                x_ref=x_ref,
                foot_pos_rel_com=(planned - self._com_base) @ R_gb.T,
                stance=stance,
                inertia=R_gb @ self._inertia_base @ R_gb.T,
                mass_kg=self.mass_kg,
                gravity_dir=-est.R_wg[2],
            )
        )


def stand_up_on(
    robot, controller: LocomotionController, stand_up_s: float = 1.5, settle_s: float = 1.0
) -> bool:
    """Blend ``robot`` (any `semloco.robot.Robot`) from its measured pose to standing, then
    balance for ``settle_s``; True when the controller ended in `ControllerMode.STAND`."""
    state = robot.read_state()
    controller.reset(state, standing=False)
    controller.stand_up(state.q, duration_s=stand_up_s)
    for _ in range(round((stand_up_s + settle_s) / robot.control_dt_s)):
        robot.apply(controller.step(robot.read_state(), None))
    return controller.mode is ControllerMode.STAND


_SWING, _STANCE, _EARLY, _LOST = (
    int(m) for m in (LegMode.SWING, LegMode.STANCE, LegMode.EARLY_CONTACT, LegMode.LOST_CONTACT)
)


@dataclass
class _Estimate:
    """One tick's state estimate (frames: w world, b base, g yaw-aligned ground)."""

    R_wb: np.ndarray
    R_wg: np.ndarray
    R_gb: np.ndarray
    up_world: np.ndarray
    up_b: np.ndarray
    gravity_b: np.ndarray
    height_m: float
    v_world: np.ndarray
    v_base: np.ndarray
    v_ground: np.ndarray


def _yaw_of(R_wb: np.ndarray) -> float:
    return math.atan2(R_wb[1, 0], R_wb[0, 0])


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _clamp(value: float, limit: float) -> float:
    return min(max(float(value), -limit), limit)


def _solve_legs(jac: np.ndarray, foot_vel: np.ndarray) -> np.ndarray:
    """Joint velocities (4, 3) that give each foot velocity, ``J⁻¹ v``; zero at singularities."""
    try:
        return np.linalg.solve(jac, foot_vel[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.zeros_like(foot_vel)
        for leg in range(len(jac)):
            if abs(np.linalg.det(jac[leg])) > 1e-9:
                out[leg] = np.linalg.solve(jac[leg], foot_vel[leg])
        return out


def _check_state(state: RobotState) -> None:
    fields = ("q", "dq", "quat_wxyz", "gyro_radps", "acc_mps2", "foot_force_n")
    # one finite sum is cheaper than six element-wise checks; a NaN or inf anywhere shows in it
    total = sum(float(getattr(state, name).sum()) for name in fields) + state.t_s
    if math.isfinite(total):
        return
    for name in fields:
        value = getattr(state, name)
        if not np.isfinite(value).all():
            raise ValueError(f"RobotState.{name} is not finite: {value}")
    if not math.isfinite(state.t_s):
        raise ValueError(f"RobotState.t_s is not finite: {state.t_s}")
    # else: finite values whose sum overflowed — nothing wrong
