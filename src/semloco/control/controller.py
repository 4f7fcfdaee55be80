"""`LocomotionController`: skill in, motor command out, at 400 Hz, simulator-agnostic.

One tick (paper App. A): advance the trot scheduler; estimate base velocity and the ground
plane from the IMU, encoders and foot sensors; swing legs track a lift-off → apex → Raibert
landing curve through IK and joint PD; stance legs get the convex MPC's forces through the
Jacobian transpose plus an impedance term that holds each foot where a non-slipping foot
would be. Stand-up, sit-down and damping behaviours share the same `step`.

A walking or balancing tick runs as named stages, each with its own module (the values they
hand on are in `semloco.control.stages`):

    sense         kinematics at the measured joint angles          `Sensed`
    schedule      `TrotScheduler` (or four legs down)              `Schedule`, `MotionTarget`
    estimate      `state_estimator.StateEstimator`                 `TickEstimate`
    references    `stance_qp.ReferenceIntegrators` (integral action, desired heading)
    foot targets  `foot_targets.FootPlanner` (swing, reach down, stance reference)
    stance QP     `stance_qp.StanceQp` → `ConvexMpc`               `MpcSolution`
    command       IK, J⁻¹, Jᵀ f and feed-forward                   `MotorCommand`
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import NamedTuple

import numpy as np

from semloco.control import kinematics
from semloco.control.controller_config import ControllerConfig
from semloco.control.estimation import GroundEstimator, VelocityEstimator
from semloco.control.foot_targets import FootPlanner
from semloco.control.gait import LegMode, Skill, TrotScheduler, loaded_legs
from semloco.control.geometry import quat_to_matrix
from semloco.control.kinematics import A1Kinematics, ik_kernel
from semloco.control.mpc import ConvexMpc, MpcSolution
from semloco.control.qp_backend import select_qp_backend
from semloco.control.stages import FootTargets, MotionTarget, Schedule, Sensed, TickEstimate
from semloco.control.stance_qp import LockedBody, ReferenceIntegrators, StancePlan, StanceQp
from semloco.control.state_estimator import StateEstimator
from semloco.control.threads import OneThread
from semloco.jit import as_array, kernel
from semloco.robot import a1
from semloco.robot.actuator import ACTUATOR_PRESETS
from semloco.robot.types import PROPRIO_FIELDS, MotorCommand, RobotState

# the real A1's joint damping: its motors' viscous friction (the default robot's too)
_A1_JOINT_DAMPING = (ACTUATOR_PRESETS["a1"].viscous_friction_nms,) * a1.NUM_JOINTS


class ControllerMode(Enum):
    """What the controller is doing."""

    DAMPING = "damping"  # all motors damped, no torque: the safe state
    STAND_UP = "stand_up"  # joint-space blend from the measured pose to the standing pose
    STAND = "stand"  # four-leg balance through the MPC
    WALK = "walk"  # trotting under a skill
    SIT_DOWN = "sit_down"  # joint-space blend to the folded pose, then damping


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

    Attributes
    ----------
    one_thread : the BLAS and OpenMP limit each tick runs in (`semloco.control.threads.OneThread`;
        a no-op with ``ControllerConfig.limit_blas_threads`` off). A loop of ticks held in it,
        ``with ctrl.one_thread: ...``, pays its ~1 µs once instead of every tick.

    Examples
    --------
    >>> ctrl = LocomotionController()
    >>> ctrl.reset(robot.read_state(), standing=True)
    >>> cmd = ctrl.step(robot.read_state(), GaitSelector().skill(1.0))
    """

    def __init__(self, config: ControllerConfig | None = None, model_path: Path | str | None = None):
        self.config = cfg = config or ControllerConfig()
        # the QP solver's libraries (ProxSuite, qpsolvers and the BLAS it brings) load now, so
        # that the tick's thread limit finds them
        select_qp_backend()
        self.one_thread = OneThread() if cfg.limit_blas_threads else contextlib.nullcontext()
        self.kin = A1Kinematics(model_path)
        self.mpc = ConvexMpc(cfg.mpc)
        self.scheduler = TrotScheduler(cfg.scheduler)
        self.ground = GroundEstimator(cfg.ground)
        self.velocity = VelocityEstimator(cfg.velocity)
        inertia, com_base = self.kin.composite_inertia(a1.STAND_POSE_RAD)
        self.mass_kg = self.kin.total_mass_kg
        hip_neutral = np.array(
            [leg.hip_pos + np.array([0.0, leg.hip_offset_y, 0.0]) for leg in self.kin.legs]
        )
        self.diagnostics = ControllerDiagnostics()
        self.mode = ControllerMode.DAMPING
        self._t_prev: float | None = None
        # the stages of a locomotion tick that keep state from tick to tick
        self._estimator = StateEstimator(self.ground, self.velocity, cfg.foot_radius_m)
        self._references = ReferenceIntegrators(cfg)
        self._feet = FootPlanner(cfg, hip_neutral)
        self._stance_qp = StanceQp(self.mpc, LockedBody(self.mass_kg, inertia, com_base))
        damping = np.array(cfg.joint_damping_nms if cfg.joint_damping_nms is not None else _A1_JOINT_DAMPING)
        self._damping_compensation = cfg.joint_damping_compensation * damping
        self._gains_by_pattern: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._trot_of: tuple[Skill | None, MotionTarget | None] = (None, None)
        self._blend_from = a1.STAND_POSE_RAD.copy()
        self._blend_to = a1.STAND_POSE_RAD.copy()
        self._blend_t = 0.0
        self._blend_duration = 1.0
        self.stand_height_m = a1.STAND_HEIGHT_M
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
        self._feet.reset(feet)
        self._t_prev = state.t_s
        self._references.reset()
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
        is ignored. With `ControllerConfig.limit_blas_threads` the tick runs its BLAS and
        OpenMP calls on one thread (`semloco.control.threads.OneThread`).
        """
        with self.one_thread:
            return self._tick(state, skill)

    def _tick(self, state: RobotState, skill: Skill | None) -> MotorCommand:
        _check_state(state)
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
            self._feet.prev_modes[:] = LegMode.STANCE
            self._references.start_walking(quat_to_matrix(state.quat_wxyz))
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
        """Walk or balance: the stages of `semloco.control.stages`, in their order."""
        sensed = self._sense(state)
        target, schedule = self._schedule(dt, skill, sensed.contact)
        self._feet.track_events(dt, schedule, sensed.feet_b_m)
        est = self._estimator.update(dt, sensed, schedule, target.walking)
        self._references.update(dt, est, target)
        feet = self._feet.plan(dt, est, target, schedule, sensed.feet_b_m)
        plan = self._stance_plan(sensed, target, schedule)
        solution = self._stance_qp.solve(est, target, self._references, plan)
        forces_b = solution.forces @ est.R_gb  # rows: R_gbᵀ f
        command = self._compose(sensed, schedule.loaded, feet, forces_b)
        self._record(schedule, solution, est)
        return command

    def _sense(self, state: RobotState) -> Sensed:
        """The measurement and the leg kinematics at its joint angles (`quat_to_matrix` and
        `A1Kinematics.update` in one compiled call)."""
        kin = self.kin
        quat, q = as_array("quat_wxyz", state.quat_wxyz, (4,)), as_array("q", state.q, (a1.NUM_JOINTS,))
        rows = kinematics.sensed_rows(quat, q, kin.stacked_legs, kin.foot_jacobians6)
        return Sensed(
            state=state,
            R_wb=rows[kinematics.R_WB_ROWS],
            feet_b_m=rows[kinematics.FEET_ROWS],
            leg_jacobians_b=rows[kinematics.LEG_JACOBIAN_ROWS].reshape(a1.NUM_LEGS, 3, 3),
            foot_jacobians6_b=kin.foot_jacobians6,
            contact=state.foot_force_n > self.config.scheduler.contact_force_n,
        )

    def _schedule(self, dt: float, skill: Skill | None, contact: np.ndarray) -> tuple[MotionTarget, Schedule]:
        """The tick's target and contact schedule: the trot under a skill, else four legs down."""
        if skill is not None:
            modes, loaded = self.scheduler.advance(dt, skill.gait.stepping_frequency_hz, contact)
            if skill is not self._trot_of[0]:  # a skill is frozen: its target too (one per skill period)
                self._trot_of = (skill, MotionTarget.trot(skill))
            target = self._trot_of[1]
        else:
            target = MotionTarget.balance(self.stand_height_m)
            modes = np.full(a1.NUM_LEGS, _STANCE)
            loaded = loaded_legs(modes)
        return target, Schedule(modes, loaded, self.scheduler.progress())

    def _stance_plan(self, sensed: Sensed, target: MotionTarget, schedule: Schedule) -> StancePlan:
        """Which legs the MPC may load over its horizon, and at which foot positions."""
        mpc_cfg = self.config.mpc
        n = mpc_cfg.horizon_steps
        if target.walking:
            stance = self.scheduler.predicted_stance(mpc_cfg.dt_s, n, target.stepping_frequency_hz)
        else:
            stance = np.ones((n, a1.NUM_LEGS), bool)
        return StancePlan(
            stance=stance,
            loaded=schedule.loaded,
            feet_b_m=sensed.feet_b_m,
            landing_b_m=self._feet.landing_b_m,
            gyro_radps=sensed.state.gyro_radps,
        )

    def _compose(
        self, sensed: Sensed, loaded: np.ndarray, feet: FootTargets, forces_b: np.ndarray
    ) -> MotorCommand:
        """Joint targets from the foot targets (IK, J⁻¹), torques from the stance forces (Jᵀ)."""
        state = sensed.state
        loaded_j, kp, kd = self._gains(loaded)
        if self.config.leg_gravity_compensation:
            gravity_tau = self.kin.leg_gravity_torques(state.q, sensed.R_wb)
        else:
            gravity_tau = np.zeros(a1.NUM_JOINTS)
        joints = (loaded_j, state.dq, gravity_tau, self._damping_compensation)  # `_JointTerms`
        rows = _joint_command(self.kin.stacked_legs, tuple(feet), sensed.leg_jacobians_b, forces_b, joints)
        return MotorCommand(q_des=rows[0], dq_des=rows[1], kp=kp.copy(), kd=kd.copy(), tau_ff=rows[2])

    def _gains(self, loaded: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-joint stance flags and gains of a contact pattern (16 patterns, made once each)."""
        key = loaded.tobytes()
        gains = self._gains_by_pattern.get(key)
        if gains is None:
            cfg = self.config
            loaded_j = np.repeat(loaded, 3)
            kp = np.where(loaded_j, cfg.stance_kp, cfg.swing_kp)
            kd = np.where(loaded_j, cfg.stance_kd, cfg.swing_kd)
            gains = self._gains_by_pattern[key] = (loaded_j, kp, kd)
        return gains

    def _record(self, schedule: Schedule, solution: MpcSolution, est: TickEstimate) -> None:
        d = self.diagnostics
        d.mode, d.leg_modes, d.mpc, d.height_m = self.mode, schedule.modes, solution, est.height_m
        d.velocity_world_mps, d.velocity_ground_mps, d.ground_up_world = (
            est.v_world_mps,
            est.v_ground_mps,
            est.up_world,
        )


def stand_up_on(
    robot, controller: LocomotionController, stand_up_s: float = 1.5, settle_s: float = 1.0
) -> bool:
    """Blend ``robot`` (any `semloco.robot.Robot`) from its measured pose to standing, then
    balance for ``settle_s``; True when the controller ended in `ControllerMode.STAND`."""
    state = robot.read_state()
    controller.reset(state, standing=False)
    controller.stand_up(state.q, duration_s=stand_up_s)
    with controller.one_thread:  # once for the loop, not every tick
        for _ in range(round((stand_up_s + settle_s) / robot.control_dt_s)):
            robot.apply(controller.step(robot.read_state(), None))
    return controller.mode is ControllerMode.STAND


_STANCE = int(LegMode.STANCE)


class _JointTerms(NamedTuple):
    """Per-joint inputs of a tick's joint command (12 each, A1 order)."""

    loaded: np.ndarray  # bool: the joint's leg is loaded
    dq: np.ndarray  # measured joint velocity
    gravity_tau: np.ndarray  # torque that holds the leg links against gravity
    damping_compensation: np.ndarray  # the passive damping the feed-forward cancels


@kernel
def _joint_command(legs, targets, jac, forces_b, joints) -> np.ndarray:
    """Joint targets (IK), joint velocities (J⁻¹ v) and feed-forward torques: Jᵀ(−f), the
    legs' gravity torques and the damping compensation (measured velocity in stance, planned
    in swing); the three (12,) rows of one (3, 12) array."""
    targets, joints = FootTargets(*targets), _JointTerms(*joints)
    out = np.empty((3, joints.dq.shape[0]))
    out[0] = ik_kernel(legs, targets.position_b_m)
    out[1] = dq_des = solve_legs(jac, targets.velocity_b_mps)
    for leg in range(jac.shape[0]):
        for i in range(3):
            # the foot pushes the ground with −f, so τ = Jᵀ(−f); swing legs have f = 0
            t = (
                jac[leg, 0, i] * forces_b[leg, 0]
                + jac[leg, 1, i] * forces_b[leg, 1]
                + jac[leg, 2, i] * forces_b[leg, 2]
            )
            j = 3 * leg + i
            # cancel the description's passive joint damping (it would brake the trunk and lift it)
            v = joints.dq[j] if joints.loaded[j] else dq_des[j]
            out[2, j] = -t + joints.gravity_tau[j] + joints.damping_compensation[j] * v
    return out


@kernel
def solve_legs(jac: np.ndarray, foot_vel: np.ndarray) -> np.ndarray:
    """Joint velocities (3n,) that give each foot velocity, ``J⁻¹ v``; zero at singularities.

    Cramer's rule per leg. An exactly singular leg zeroes every leg whose determinant is
    within 1e-9 of zero.
    """
    legs = jac.shape[0]
    out = np.zeros(3 * legs)
    dets = np.empty(legs)
    singular = False
    for leg in range(legs):
        J = jac[leg]
        a, b, c, d, e, f, g, h, i = (
            J[0, 0],
            J[0, 1],
            J[0, 2],
            J[1, 0],
            J[1, 1],
            J[1, 2],
            J[2, 0],
            J[2, 1],
            J[2, 2],
        )
        v0, v1, v2 = foot_vel[leg, 0], foot_vel[leg, 1], foot_vel[leg, 2]
        m0, m1, m2 = e * i - f * h, d * i - f * g, d * h - e * g
        det = a * m0 - b * m1 + c * m2
        dets[leg] = det
        if det == 0.0:
            singular = True
            continue
        out[3 * leg] = (m0 * v0 - (b * i - c * h) * v1 + (b * f - c * e) * v2) / det
        out[3 * leg + 1] = (-m1 * v0 + (a * i - c * g) * v1 - (a * f - c * d) * v2) / det
        out[3 * leg + 2] = (m2 * v0 - (a * h - b * g) * v1 + (a * e - b * d) * v2) / det
    if singular:
        for leg in range(legs):
            if abs(dets[leg]) <= 1e-9:
                out[3 * leg : 3 * leg + 3] = 0.0
    return out


_STATE_FIELDS = PROPRIO_FIELDS  # what a tick reads of a state: all but the torque estimate
_STATE_SHAPES = ((a1.NUM_JOINTS,), (a1.NUM_JOINTS,), (4,), (3,), (3,), (a1.NUM_LEGS,))


def _check_state(state: RobotState) -> None:
    """Refuse a state the compiled stages cannot read: they index its arrays without bounds
    checks, and a NaN or inf would run through every stage."""
    arrays = q, dq, quat, gyro, acc, force = (
        state.q, state.dq, state.quat_wxyz, state.gyro_radps, state.acc_mps2, state.foot_force_n
    )  # fmt: skip
    # numpy arrays only (the kernel takes no other); the shapes it compares ~2× faster than Python
    arrays_only = type(q) is type(dq) is type(quat) is type(gyro) is type(acc) is type(force) is np.ndarray
    total, shaped = _total_if_shaped(*arrays) if arrays_only else (0.0, False)
    if not shaped:
        want = dict(zip(_STATE_FIELDS, _STATE_SHAPES, strict=True))
        got = {
            k: v.shape if isinstance(v, np.ndarray) else type(v).__name__
            for k, v in zip(_STATE_FIELDS, arrays, strict=True)
        }
        raise ValueError(f"RobotState fields must be numpy arrays of shapes {want}, got {got}")
    # one finite sum is cheaper than six element-wise checks; a NaN or inf anywhere shows in it
    if math.isfinite(total + state.t_s):
        return
    for name in _STATE_FIELDS:
        value = getattr(state, name)
        if not np.isfinite(value).all():
            raise ValueError(f"RobotState.{name} is not finite: {value}")
    if not math.isfinite(state.t_s):
        raise ValueError(f"RobotState.t_s is not finite: {state.t_s}")
    # else: finite values whose sum overflowed — nothing wrong


@kernel
def _total_if_shaped(q, dq, quat, gyro, acc, force) -> tuple[float, bool]:
    """The sum of every entry, and whether each field has its `RobotState` shape."""
    shaped = (q.shape, dq.shape, quat.shape, gyro.shape, acc.shape, force.shape) == _STATE_SHAPES
    total = q.sum() + dq.sum() + quat.sum() + gyro.sum() + acc.sum() + force.sum()
    return total, shaped
