"""`ControllerConfig`: the gains and settings of `LocomotionController`, with their sources."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from semloco.control.estimation import GroundEstimatorConfig, VelocityEstimatorConfig
from semloco.control.gait import SchedulerConfig
from semloco.control.mpc import MpcConfig
from semloco.robot import a1


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and settings of `LocomotionController` (each with where it comes from).

    Attributes
    ----------
    control_dt_s : nominal control period (`semloco.robot.a1.CONTROL_DT_S`, 2.5 ms, paper).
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
    joint_damping_compensation : fraction of the passive joint damping that is cancelled by
        feed-forward torque (0 turns it off).
    joint_damping_nms : the passive joint damping of the robot driven (N·m·s/rad, 12 values in
        A1 joint order) that the compensation cancels; None: the real A1's, i.e. the ``"a1"``
        profile's motor friction (`semloco.robot.actuator.ACTUATOR_PRESETS`), which is also the
        default simulated robot. It must match the robot: cancelling damping that is not there
        is negative damping (with the MJCF's 2 N·m·s/rad cancelled on the a1 robot, it falls
        within ~1 s). The env and ``semloco walk`` pass the simulated robot's own
        (`semloco.robot.MujocoRobot.joint_damping_nms`; the ``"ideal"`` robot keeps the MJCF's).
    limit_blas_threads : run each tick's BLAS and OpenMP calls on one thread (its small
        matrices are much slower with several; `semloco.control.threads.OneThread`). The rest
        of the process keeps its own thread settings.
    """

    control_dt_s: float = a1.CONTROL_DT_S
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
    joint_damping_nms: tuple[float, ...] | None = None
    limit_blas_threads: bool = True
    mpc: MpcConfig = field(default_factory=MpcConfig)
    scheduler: SchedulerConfig = field(default_factory=SchedulerConfig)
    ground: GroundEstimatorConfig = field(default_factory=GroundEstimatorConfig)
    velocity: VelocityEstimatorConfig = field(default_factory=VelocityEstimatorConfig)

    def __post_init__(self):
        if self.joint_damping_nms is not None:
            damping = tuple(float(v) for v in self.joint_damping_nms)
            if len(damping) != 12 or not all(math.isfinite(v) and v >= 0 for v in damping):
                raise ValueError(
                    "ControllerConfig.joint_damping_nms must be 12 finite values ≥ 0, "
                    f"got {self.joint_damping_nms!r}"
                )
            object.__setattr__(self, "joint_damping_nms", damping)
        for name in ("control_dt_s", "swing_kp", "stance_kp", "stand_kp", "max_tick_dt_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ControllerConfig.{name} must be positive, got {value}")
