"""The boundary between control and any robot backend: `RobotState` in, `MotorCommand` out."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from semloco.robot.a1 import NUM_JOINTS, NUM_LEGS


@dataclass
class RobotState:
    """What the A1 itself measures, at one instant.

    Attributes
    ----------
    t_s : float
        Timestamp of the measurement (s).
    q, dq, tau_est : (12,) float arrays
        Joint angles (rad), velocities (rad/s) and estimated torques (Nm), A1 joint order.
    quat_wxyz : (4,) float array
        IMU orientation, base-to-world, (w, x, y, z).
    gyro_radps : (3,) float array
        Base angular velocity in the base frame (rad/s).
    acc_mps2 : (3,) float array
        Accelerometer (specific force) in the base frame (m/s²); ≈ (0, 0, 9.81) at rest.
    foot_force_n : (4,) float array
        Foot contact-force sensor readings (N), leg order FR, FL, RR, RL.
    """

    t_s: float = 0.0
    q: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    dq: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    tau_est: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    quat_wxyz: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    gyro_radps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acc_mps2: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 9.81]))
    foot_force_n: np.ndarray = field(default_factory=lambda: np.zeros(NUM_LEGS))


@dataclass
class MotorCommand:
    """The A1's hybrid motor command, per joint (A1 order, shape (12,) each).

    The motor driver applies ``tau = kp (q_des - q) + kd (dq_des - dq) + tau_ff``, clipped
    to the motor's torque limit. ``kp = kd = 0`` with ``tau_ff = 0`` leaves a joint limp.
    """

    q_des: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    dq_des: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    kp: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    kd: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))
    tau_ff: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))

    @classmethod
    def damping(cls, kd: float = 5.0) -> MotorCommand:
        """All motors in damping: no position loop, no feed-forward torque."""
        return cls(kd=np.full(NUM_JOINTS, float(kd)))

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The motor law's torque (Nm, unclipped) at joint state ``q``, ``dq``."""
        return self.kp * (self.q_des - q) + self.kd * (self.dq_des - dq) + self.tau_ff


@dataclass
class PrivilegedState:
    """Simulator ground truth that no real A1 measures; for metrics, oracles and debugging.

    Attributes
    ----------
    base_pos_m : (3,) world position of the trunk frame.
    base_quat_wxyz : (4,) world orientation of the trunk.
    base_lin_vel_world_mps : (3,) trunk linear velocity in the world frame.
    base_ang_vel_world_radps : (3,) trunk angular velocity in the world frame.
    foot_pos_world_m : (4, 3) foot centres in the world frame.
    foot_ground_geoms : (4,) names of the geoms each foot touches ("" when in the air).
    trunk_ground_contact : bool, whether the trunk, a hip or a thigh touches the environment.
    foot_force_n : (4,) true normal force on each foot (the touch sensors, no noise); None
        where a source cannot tell.
    """

    base_pos_m: np.ndarray
    base_quat_wxyz: np.ndarray
    base_lin_vel_world_mps: np.ndarray
    base_ang_vel_world_radps: np.ndarray
    foot_pos_world_m: np.ndarray
    foot_ground_geoms: tuple[str, ...]
    trunk_ground_contact: bool
    foot_force_n: np.ndarray | None = None


PROPRIO_FIELDS: tuple[str, ...] = ("q", "dq", "quat_wxyz", "gyro_radps", "acc_mps2", "foot_force_n")
"""The `RobotState` fields of a proprioceptive vector, in its order: all the A1 measures but
``tau_est``."""


def _proprio_slices() -> dict[str, slice]:
    state, start, slices = RobotState(), 0, {}
    for name in PROPRIO_FIELDS:
        size = getattr(state, name).size
        slices[name] = slice(start, start + size)
        start += size
    return slices


PROPRIO_SLICES: dict[str, slice] = _proprio_slices()
"""Where each of `PROPRIO_FIELDS` lies in a proprioceptive vector (``"quat_wxyz"``: 24:28)."""
PROPRIO_DIM: int = PROPRIO_SLICES[PROPRIO_FIELDS[-1]].stop
"""Length of a proprioceptive vector: 12 q + 12 q̇ + 4 quaternion + 3 gyro + 3 accelerometer
+ 4 foot forces = 38."""
