"""`MujocoRobot`: the A1 in MuJoCo, driven exactly as the real motor drivers drive it."""

from __future__ import annotations

import math
import warnings
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from semloco.robot import a1
from semloco.robot.actuator import ActuatorModel, TorqueEnvelope, absolute_power_w
from semloco.robot.model_check import check_model
from semloco.robot.profiles import DEFAULT_PROFILE, RobotProfile, robot_profile
from semloco.robot.safety import SafetyLimits
from semloco.robot.sensing import RECORD_ACC as _ACC
from semloco.robot.sensing import RECORD_DQ as _DQ
from semloco.robot.sensing import RECORD_FF as _FF
from semloco.robot.sensing import RECORD_GYRO as _GYRO
from semloco.robot.sensing import RECORD_Q as _Q
from semloco.robot.sensing import RECORD_QUAT as _QUAT
from semloco.robot.sensing import RECORD_SIZE as _RECORD
from semloco.robot.sensing import RECORD_TAU as _TAU
from semloco.robot.sensing import SensorModel, SensorProfile, record_into, record_sources
from semloco.robot.types import MotorCommand, PrivilegedState, RobotState

SubstepCallback = Callable[[mujoco.MjModel, mujoco.MjData], None]
"""Called before every physics substep (terrain drag, pushes, ...)."""


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of white Gaussian noise added to each measured channel."""

    q_rad: float = 0.0
    dq_radps: float = 0.0
    gyro_radps: float = 0.0
    acc_mps2: float = 0.0
    foot_force_n: float = 0.0

    def __post_init__(self):
        for name, value in vars(self).items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"SensorNoise.{name} must be finite and ≥ 0, got {value}")


@dataclass(frozen=True)
class MujocoRobotConfig:
    """Timing, measurement and safety settings of the simulated A1.

    Attributes
    ----------
    control_dt_s : period of one `MujocoRobot.apply` call (`a1.CONTROL_DT_S`, 2.5 ms = 400 Hz).
    sim_dt_s : physics step; must divide ``control_dt_s``. 1.25 ms is stable for the A1
        with ``implicitfast`` and twice as fast as 0.5 ms (see ``semloco bench perf``).
    latency_s : age of the state `read_state` returns (multiple of ``sim_dt_s``).
    noise : measurement noise.
    limits : the command safety layer's limits.
    profile : the simulated A1 (`semloco.robot.profiles`): ``"a1"`` (the default, the real
        one's motors and sensors) or ``"ideal"`` (a ±33.5 Nm clip, exact sensing, no latency).
        ``actuator`` and ``sensing``, when given, replace the profile's.
    actuator : the joint motor model (torque–speed envelope, friction, wire-quantised gains;
        `semloco.robot.actuator.ACTUATOR_PRESETS`); ``None``: the profile's.
    sensing : the sensors as a `SensorProfile` (`semloco.robot.SENSOR_PRESETS`); ``None``:
        the profile's. With an ideal one, ``latency_s`` delays the state and ``noise`` adds white
        noise to each channel; with any other, a non-zero ``latency_s`` replaces its
        ``state_latency_s`` and each non-zero ``noise`` field replaces the white noise of that
        channel (`sensor_profile` is the combination). Both latencies must be multiples of
        ``sim_dt_s``.
    """

    control_dt_s: float = a1.CONTROL_DT_S
    sim_dt_s: float = 0.00125
    latency_s: float = 0.0
    noise: SensorNoise = field(default_factory=SensorNoise)
    limits: SafetyLimits = field(default_factory=SafetyLimits)
    actuator: ActuatorModel | None = None
    sensing: SensorProfile | None = None
    profile: str | RobotProfile = DEFAULT_PROFILE

    def __post_init__(self):
        if not (self.sim_dt_s > 0 and self.control_dt_s > 0):
            raise ValueError(
                f"time steps must be positive: sim_dt_s={self.sim_dt_s}, control_dt_s={self.control_dt_s}"
            )
        ratio = self.control_dt_s / self.sim_dt_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"sim_dt_s={self.sim_dt_s} must divide control_dt_s={self.control_dt_s} into whole substeps"
            )
        lag = self.latency_s / self.sim_dt_s
        if self.latency_s < 0 or abs(lag - round(lag)) > 1e-9:
            raise ValueError(
                f"latency_s={self.latency_s} must be ≥ 0 and a multiple of sim_dt_s={self.sim_dt_s}"
            )
        if self.sensing is not None and not isinstance(self.sensing, SensorProfile):
            raise ValueError(f"sensing must be a SensorProfile or None, got {self.sensing!r}")
        if self.actuator is not None and not isinstance(self.actuator, ActuatorModel):
            raise ValueError(f"actuator must be an ActuatorModel or None, got {self.actuator!r}")
        robot_profile(self.profile)  # an unknown name fails here, listing the known ones
        profile = self.sensor_profile
        for name in ("state_latency_s", "command_latency_s"):
            value = 0.0 if profile is None else getattr(profile, name)
            steps = value / self.sim_dt_s
            if abs(steps - round(steps)) > 1e-9:
                raise ValueError(f"sensing.{name}={value} must be a multiple of sim_dt_s={self.sim_dt_s}")

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return round(self.control_dt_s / self.sim_dt_s)

    @property
    def profile_name(self) -> str:
        """The name of ``profile`` (what reports and stored runs record)."""
        return robot_profile(self.profile).name

    @property
    def actuator_model(self) -> ActuatorModel:
        """The joint motor model the robot applies: ``actuator``, else the profile's."""
        return self.actuator if self.actuator is not None else robot_profile(self.profile).actuator

    @property
    def sensor_profile(self) -> SensorProfile | None:
        """The profile `read_state` applies: ``sensing`` (else the profile's) with the
        ``latency_s`` and ``noise`` overrides; ``None`` for exact measurements (an ideal one)."""
        sensing = self.sensing if self.sensing is not None else robot_profile(self.profile).sensing
        if sensing.is_ideal:
            return None
        n = self.noise
        return sensing.with_overrides(
            state_latency_s=self.latency_s,
            q_noise_rad=n.q_rad,
            dq_noise_radps=n.dq_radps,
            gyro_noise_radps=n.gyro_radps,
            acc_noise_mps2=n.acc_mps2,
            foot_force_noise_n=n.foot_force_n,
        )

    @property
    def latency_steps(self) -> int:
        """Physics steps by which the reported state lags the simulation."""
        profile = self.sensor_profile
        latency_s = self.latency_s if profile is None else profile.state_latency_s
        return round(latency_s / self.sim_dt_s)

    @property
    def command_latency_steps(self) -> int:
        """Physics steps before a command passed to `MujocoRobot.apply` acts."""
        profile = self.sensor_profile
        return 0 if profile is None else round(profile.command_latency_s / self.sim_dt_s)


def _as_slice(index: np.ndarray):
    """``index`` as a slice when it is a contiguous increasing run, else unchanged."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


class MujocoRobot:
    """The simulated A1.

    Every physics substep applies the A1 motor law
    ``tau = kp (q_des - q) + kd (dq_des - dq) + tau_ff``, limited by the motor's torque–speed
    envelope (`MujocoRobotConfig.actuator_model`) and by the model's actuator ``ctrlrange``
    where that is lower (`torque_limit_nm`), as the real motor drivers do at their own rate.
    `read_state` reports only what the A1 measures (joint encoders, motor torque estimate,
    IMU, foot force sensors), with the configured noise and latency; ground truth is available
    only through `privileged_state`.

    Parameters
    ----------
    model : a compiled scene containing the A1 (see `semloco.sim.scene.build_walk_scene`).
    config : timing, noise and safety settings.
    rng : random generator for measurement noise.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: MujocoRobotConfig | None = None,
        rng: np.random.Generator | None = None,
    ):
        check_model(model)
        self.config = config or MujocoRobotConfig()
        self.model = model
        self.model.opt.timestep = self.config.sim_dt_s
        self.data = mujoco.MjData(model)
        # its arrays, read once: each attribute read makes a new numpy view (~0.5 µs), and the
        # buffers live as long as the MjData
        self._qpos, self._qvel, self._ctrl = self.data.qpos, self.data.qvel, self.data.ctrl
        self._sensordata = self.data.sensordata
        self.control_dt_s = self.config.control_dt_s
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.before_substep: list[SubstepCallback] = []

        def jid(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        def sensor_adr(name):
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
            return model.sensor_adr[sid]

        joint_ids = [jid(n) for n in a1.JOINT_NAMES]
        self._qadr = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self._vadr = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self._act = np.array(
            [next(i for i in range(model.nu) if model.actuator_trnid[i, 0] == j) for j in joint_ids]
        )
        # contiguous index runs (the usual layout) become slices: views instead of gathers in
        # the per-substep motor law
        self._qadr_ix, self._vadr_ix, self._act_ix = (
            _as_slice(ix) for ix in (self._qadr, self._vadr, self._act)
        )
        self._trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, a1.TRUNK_BODY)
        root = next(
            j
            for j in range(model.njnt)
            if model.jnt_bodyid[j] == self._trunk and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE
        )
        self._root_q = model.jnt_qposadr[root]
        self._root_v = model.jnt_dofadr[root]
        self._quat_adr = sensor_adr(a1.IMU_QUAT_SENSOR)
        self._gyro_adr = sensor_adr(a1.IMU_GYRO_SENSOR)
        self._acc_adr = sensor_adr(a1.IMU_ACC_SENSOR)
        self._ff_adr = np.array([sensor_adr(n) for n in a1.FOOT_FORCE_SENSORS])
        # where each entry of a measurement record comes from (`sensing.record_into`)
        self._record_src = record_sources(
            self._qadr, self._vadr, self._quat_adr, self._gyro_adr, self._acc_adr, self._ff_adr
        )
        self._index_contacts(model)
        self._actuator = self.config.actuator_model
        self._envelope = TorqueEnvelope(self._actuator, torque_limit_nm=self._ctrl_limit_nm(self._actuator))
        self._actuator.set_joint_friction(model, self._vadr)
        self._cmd = MotorCommand.damping(kd=0.0)
        self._tau = np.zeros(a1.NUM_JOINTS)
        self._dt = float(self.config.sim_dt_s)
        self.energy_j = 0.0
        """Motor work Σ|τ·q̇|·dt (J) since the last `reset`, summed while ``track_energy``."""
        self.track_energy = False
        self._lag_steps = self.config.latency_steps
        self._history = np.zeros((self._lag_steps + 1, _RECORD))
        self._head = 0
        profile = self.config.sensor_profile
        self._sensor = None if profile is None else SensorModel(profile)
        """The sensor errors of this episode; ``None`` with an ideal sensing profile."""
        self._state_latency_s = 0.0 if profile is None else profile.state_latency_s
        self._cmd_lag = self.config.command_latency_steps
        # (first substep, motor inputs): each command is quantised once, when it is applied
        self._pending: deque[tuple[int, np.ndarray]] = deque()
        self._acting = self._motor_inputs(self._cmd)  # the inputs the drivers act on now
        self._substep = 0
        self.reset()

    def _index_contacts(self, model: mujoco.MjModel) -> None:
        """Lookup arrays for `privileged_state`: robot geoms, each body's foot (or -1), the
        trunk-and-upper-leg bodies, and every geom's name."""
        self._foot_bodies = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in a1.FOOT_BODIES]
        )
        robot_bodies = [b for b in range(model.nbody) if model.body_rootid[b] == self._trunk]
        self._is_robot_geom = np.isin(model.geom_bodyid, robot_bodies)
        body_names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in robot_bodies}
        upper = {a1.TRUNK_BODY, *a1.THIGH_BODIES, *(f"{leg}_hip" for leg in a1.LEG_NAMES)}
        upper_bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in upper & body_names]
        self._leg_of_body = np.full(model.nbody, -1)
        self._leg_of_body[self._foot_bodies] = np.arange(a1.NUM_LEGS)
        self._is_upper_body = np.zeros(model.nbody, bool)
        self._is_upper_body[upper_bodies] = True
        self._geom_names = [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}" for g in range(model.ngeom)
        ]

    # --- simulation control -------------------------------------------------------------
    def reset(
        self,
        joint_pos_rad: np.ndarray | None = None,
        base_pos_m=(0.0, 0.0, 0.269),
        base_quat_wxyz=(1.0, 0.0, 0.0, 0.0),
    ) -> RobotState:
        """Put the robot at a pose with zero velocity and zero command; return its state."""
        mujoco.mj_resetData(self.model, self.data)
        q = a1.STAND_POSE_RAD if joint_pos_rad is None else np.asarray(joint_pos_rad, float)
        if q.shape != (a1.NUM_JOINTS,) or not np.isfinite(q).all():
            raise ValueError(f"joint_pos_rad must be 12 finite angles, got {q!r}")
        self.data.qpos[self._root_q : self._root_q + 3] = base_pos_m
        self.data.qpos[self._root_q + 3 : self._root_q + 7] = base_quat_wxyz
        self.data.qpos[self._qadr] = q
        mujoco.mj_forward(self.model, self.data)
        self._cmd = MotorCommand.damping(kd=0.0)
        self._tau[:] = 0.0
        self.energy_j = 0.0
        self._pending.clear()
        self._acting = self._motor_inputs(self._cmd)
        self._substep = 0
        if self._sensor is not None:
            self._sensor.reset(self.rng, float(self.data.time))
        self._record()
        self._history[:] = self._history[self._head]
        return self.read_state()

    def apply(self, cmd: MotorCommand) -> None:
        """Clamp ``cmd`` through the safety layer and run one control period of physics.

        With a command latency the command starts acting that many physics steps later (the
        previous one acting meanwhile), as a command sent over the A1's UDP link does.
        """
        # `clamp_command`, then the drivers' inputs, in one compiled call
        inputs = self._actuator.clamped_driver_inputs(cmd, self.config.limits)
        if self._cmd_lag:
            self._pending.append((self._substep + self._cmd_lag, inputs))
        else:
            self._acting = inputs
        data, qadr, vadr, act = self.data, self._qadr_ix, self._vadr_ix, self._act_ix
        pending, envelope, qpos, qvel = self._pending, self._envelope, self._qpos, self._qvel
        for _ in range(self.config.substeps):
            while pending and pending[0][0] <= self._substep:
                self._acting = pending.popleft()[1]
            for callback in self.before_substep:
                callback(self.model, data)
            envelope.motor_torque(self._acting, qpos[qadr], qvel[vadr], self._tau)
            self._ctrl[act] = self._tau  # the delivered torque
            mujoco.mj_step(self.model, data)
            if self.track_energy:  # motor work Σ|τ·q̇|·dt, for benchmarks (off in the plain walk)
                self.energy_j += absolute_power_w(self._tau, qvel[vadr]) * self._dt
            self._substep += 1
            if self._lag_steps:
                self._record()
        if not self._lag_steps:
            self._record()

    def _motor_inputs(self, cmd: MotorCommand) -> np.ndarray:
        """``cmd`` as the motor drivers receive it (`ActuatorModel.driver_inputs`)."""
        return self._actuator.driver_inputs(cmd)

    def _ctrl_limit_nm(self, actuator: ActuatorModel) -> float:
        """The torque the model's actuator ``ctrlrange`` allows every joint both ways (inf when
        unlimited); a warning says so when it is below ``actuator``'s envelope peak.

        The motors then deliver the lower of the two (`TorqueEnvelope`), so MuJoCo's own
        clip at the ctrlrange never acts.
        """
        act = self._act
        limited = self.model.actuator_ctrllimited[act].astype(bool)
        lower, upper = self.model.actuator_ctrlrange[act].T
        bounds = np.minimum(upper, -lower)[limited]
        limit_nm = float(bounds.min()) if bounds.size else math.inf
        if not limit_nm > 0.0:
            raise ValueError(
                f"the model's actuator ctrlrange {self.model.actuator_ctrlrange[act].tolist()} "
                "leaves a joint no torque in one direction"
            )
        peak_nm = max(actuator.peak_torque_nm, actuator.braking_torque_nm)
        if limit_nm < peak_nm:
            warnings.warn(
                f"the model's actuator ctrlrange allows ±{limit_nm:g} Nm, below the motor model's "
                f"{peak_nm:g} Nm: the motors deliver at most {limit_nm:g} Nm",
                UserWarning,
                stacklevel=3,
            )
        return limit_nm

    @property
    def torque_limit_nm(self) -> float:
        """The largest torque a joint motor delivers (Nm): the lower of the motor model's
        envelope peak and the model's actuator ``ctrlrange``."""
        return self._envelope.max_torque_nm

    def apply_base_force(self, force_world_n: np.ndarray) -> None:
        """Apply a constant external force (N, world frame) at the trunk until changed."""
        self.data.xfrc_applied[self._trunk, :3] = force_world_n

    @property
    def joint_damping_nms(self) -> tuple[float, ...]:
        """The passive damping (N·m·s/rad) MuJoCo applies to each joint, A1 order: what a
        controller's damping compensation must cancel (`ControllerConfig.joint_damping_nms`)."""
        return tuple(float(v) for v in self.model.dof_damping[self._vadr])

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    # --- measurements ---------------------------------------------------------------------
    def _record(self) -> None:
        self._head = (self._head + 1) % len(self._history)
        record_into(
            self._history[self._head], self._qpos, self._qvel, self._tau, self._sensordata, self._record_src
        )

    def read_state(self) -> RobotState:
        """The A1's own measurements, ``latency_s`` old, with noise (or as the profile says)."""
        lag = self._lag_steps
        r = self._history[(self._head - lag) % len(self._history)]
        if self._sensor is not None:
            return self._sensor.measure(r, float(self.data.time) - self._state_latency_s, self.rng)
        n = self.config.noise
        rng = self.rng

        def noisy(x, std):
            return x + rng.normal(0.0, std, x.shape) if std > 0 else x.copy()

        return RobotState(
            t_s=float(self.data.time) - self.config.latency_s,
            q=noisy(r[_Q], n.q_rad),
            dq=noisy(r[_DQ], n.dq_radps),
            tau_est=r[_TAU].copy(),
            quat_wxyz=r[_QUAT].copy(),
            gyro_radps=noisy(r[_GYRO], n.gyro_radps),
            acc_mps2=noisy(r[_ACC], n.acc_mps2),
            foot_force_n=np.maximum(noisy(r[_FF], n.foot_force_n), 0.0),
        )

    def privileged_state(self) -> PrivilegedState:
        """Simulator ground truth (no real A1 can report this)."""
        d, m = self.data, self.model
        feet = [""] * a1.NUM_LEGS
        upper_contact = False
        if d.ncon:
            # contacts between a robot geom and anything else, robot side first
            g1, g2 = d.contact.geom1, d.contact.geom2
            r1 = self._is_robot_geom[g1]
            across = r1 != self._is_robot_geom[g2]
            robot, other = np.where(r1, g1, g2)[across], np.where(r1, g2, g1)[across]
            body = m.geom_bodyid[robot]
            leg = self._leg_of_body[body]
            for i in np.flatnonzero(leg >= 0).tolist():  # in contact order: the last one names it
                feet[leg[i]] = self._geom_names[other[i]]
            upper_contact = bool(self._is_upper_body[body[leg < 0]].any())
        rq, rv = self._root_q, self._root_v
        quat = d.qpos[rq + 3 : rq + 7].copy()
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        return PrivilegedState(
            base_pos_m=d.qpos[rq : rq + 3].copy(),
            base_quat_wxyz=quat,
            base_lin_vel_world_mps=d.qvel[rv : rv + 3].copy(),
            base_ang_vel_world_radps=rot.reshape(3, 3) @ d.qvel[rv + 3 : rv + 6],
            foot_pos_world_m=d.xpos[self._foot_bodies].copy(),
            foot_ground_geoms=tuple(feet),
            trunk_ground_contact=upper_contact,
            foot_force_n=d.sensordata[self._ff_adr].copy(),
        )
