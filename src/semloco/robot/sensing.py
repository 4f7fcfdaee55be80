"""What the A1's sensors report: `SensorProfile` presets and the `SensorModel` that applies one.

A profile describes every measured channel of the A1 as the real robot delivers it over its
UDP link: quantised, noisy joint encoders; a raw 6-axis IMU with per-power-up biases; an
orientation from the onboard attitude filter (roll/pitch held by gravity, yaw drifting
because a 6-axis IMU has no heading reference); noisy, offset foot-force sensors; and the age
of the state and the delay of a command. The numbers and their sources are in
``assets/a1/README.md`` ("Sensing model").

`SensorModel` holds the per-episode random state (biases, drift rate, the attitude filter's
error), drawn from the robot's generator at `SensorModel.reset`, and turns one recorded true
measurement into a `RobotState`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import NamedTuple

import numpy as np

from semloco.jit import kernel
from semloco.robot import a1
from semloco.robot.types import RobotState

GRAVITY_MPS2 = 9.81

# Layout of one flat true-measurement record (`MujocoRobot` keeps a history of them for the
# state latency): joint angles, velocities, torque estimates, IMU quaternion, gyro,
# accelerometer, foot forces.
RECORD_Q, RECORD_DQ, RECORD_TAU, RECORD_QUAT, RECORD_GYRO, RECORD_ACC, RECORD_FF = (
    slice(0, 12),
    slice(12, 24),
    slice(24, 36),
    slice(36, 40),
    slice(40, 43),
    slice(43, 46),
    slice(46, 50),
)
RECORD_SIZE = 50

# The A1 joint motor: 14-bit rotor encoder (position command scaled by 16384 / 2π in Unitree's
# motor protocol) behind a 9.1:1 planetary gear, so one count is 2π / (16384 · 9.1) at the joint.
A1_GEAR_RATIO = 9.1
A1_ROTOR_ENCODER_COUNTS = 16384
A1_ENCODER_RESOLUTION_RAD = 2.0 * math.pi / (A1_ROTOR_ENCODER_COUNTS * A1_GEAR_RATIO)


@dataclass(frozen=True)
class SensorProfile:
    """How each channel of the A1's state differs from the truth.

    Every ``*_noise_*`` is the standard deviation of white Gaussian noise drawn per reading;
    every ``*_bias_*`` / ``*_offset_*`` is the standard deviation of a constant drawn once per
    episode (at `SensorModel.reset`). Zero switches a term off.

    Attributes
    ----------
    encoder_resolution_rad : joint-angle quantum at the joint (0: no quantisation). Readings
        are ``round((q + noise) / resolution) * resolution``.
    q_noise_rad, dq_noise_radps : joint angle and velocity noise.
    gyro_noise_radps, gyro_bias_radps : raw gyroscope noise and per-episode bias (3 axes).
    acc_noise_mps2, acc_bias_mps2 : raw accelerometer noise and per-episode bias (3 axes).
        The attitude filter levels itself to the biased accelerometer, so the reported roll
        and pitch carry the constant tilt ``(b_y / g, -b_x / g)``.
    tilt_error_rad, tilt_time_constant_s : the attitude filter's slowly varying roll and pitch
        error: a first-order Gauss–Markov process with this stationary standard deviation and
        correlation time (gravity pulls the estimate back on that time scale).
    yaw_drift_radps : standard deviation of the per-episode residual yaw-rate bias of the
        attitude filter; the reported heading error grows as ``rate · t``.
    foot_force_noise_n, foot_force_offset_n : foot-sensor noise and per-foot offset (N).
        Readings stay ≥ 0.
    state_latency_s : age of the state `read_state` returns.
    command_latency_s : delay before a command passed to ``apply`` reaches the motors (the
        previous command acts meanwhile).
    """

    encoder_resolution_rad: float = 0.0
    q_noise_rad: float = 0.0
    dq_noise_radps: float = 0.0
    gyro_noise_radps: float = 0.0
    gyro_bias_radps: float = 0.0
    acc_noise_mps2: float = 0.0
    acc_bias_mps2: float = 0.0
    tilt_error_rad: float = 0.0
    tilt_time_constant_s: float = 1.0
    yaw_drift_radps: float = 0.0
    foot_force_noise_n: float = 0.0
    foot_force_offset_n: float = 0.0
    state_latency_s: float = 0.0
    command_latency_s: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"SensorProfile.{f.name} must be finite and ≥ 0, got {value!r}")
        if self.tilt_time_constant_s <= 0.0:
            raise ValueError(
                f"SensorProfile.tilt_time_constant_s must be positive, got {self.tilt_time_constant_s}"
            )

    @property
    def is_ideal(self) -> bool:
        """Whether every channel is exact and immediate (the ``"ideal"`` profile)."""
        return all(getattr(self, f.name) == 0.0 for f in fields(self) if f.name != "tilt_time_constant_s")

    def with_overrides(
        self,
        *,
        state_latency_s: float = 0.0,
        q_noise_rad: float = 0.0,
        dq_noise_radps: float = 0.0,
        gyro_noise_radps: float = 0.0,
        acc_noise_mps2: float = 0.0,
        foot_force_noise_n: float = 0.0,
    ) -> SensorProfile:
        """This profile with each non-zero argument replacing the field of that name."""
        given = {
            "state_latency_s": state_latency_s,
            "q_noise_rad": q_noise_rad,
            "dq_noise_radps": dq_noise_radps,
            "gyro_noise_radps": gyro_noise_radps,
            "acc_noise_mps2": acc_noise_mps2,
            "foot_force_noise_n": foot_force_noise_n,
        }
        return replace(self, **{k: v for k, v in given.items() if v != 0.0})


SENSOR_PRESETS: dict[str, SensorProfile] = {
    # Unitree A1 as delivered by unitree_legged_sdk 3.x; see assets/a1/README.md for sources.
    "a1": SensorProfile(
        encoder_resolution_rad=A1_ENCODER_RESOLUTION_RAD,
        q_noise_rad=1e-4,
        dq_noise_radps=0.05,
        gyro_noise_radps=0.002,
        gyro_bias_radps=0.005,
        acc_noise_mps2=0.02,
        acc_bias_mps2=0.05,
        tilt_error_rad=0.005,
        tilt_time_constant_s=1.0,
        yaw_drift_radps=1.5e-5,
        foot_force_noise_n=2.0,
        foot_force_offset_n=3.0,
        state_latency_s=0.0025,
        command_latency_s=0.0025,
    ),
    # exact, immediate measurements
    "ideal": SensorProfile(),
}
"""Named sensing profiles: ``"a1"`` (the real robot) and ``"ideal"`` (exact and immediate)."""


@kernel
def _quat_mul(p, q) -> tuple[float, float, float, float]:
    """Hamilton product ``p ⊗ q`` of (w, x, y, z) quaternions (4-tuples)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def estimated_quaternion(quat_wxyz, yaw_error_rad: float, roll_error_rad: float, pitch_error_rad: float):
    """The attitude filter's output for the true orientation ``quat_wxyz`` (base to world).

    ``q_yaw(ψ) ⊗ q ⊗ q_x(φ) ⊗ q_y(θ)``: the heading error ψ turns about the world vertical,
    the roll/pitch errors φ, θ about the base axes.
    """
    w, x, y, z = (float(v) for v in quat_wxyz)
    return _estimated_quaternion(
        w, x, y, z, float(yaw_error_rad), float(roll_error_rad), float(pitch_error_rad)
    )


@kernel
def _estimated_quaternion(w, x, y, z, yaw_error_rad, roll_error_rad, pitch_error_rad) -> np.ndarray:
    hy, hr, hp = 0.5 * yaw_error_rad, 0.5 * roll_error_rad, 0.5 * pitch_error_rad
    cr, sr, cp, sp = math.cos(hr), math.sin(hr), math.cos(hp), math.sin(hp)
    tilt = (cr * cp, sr * cp, cr * sp, sr * sp)  # q_x(φ) ⊗ q_y(θ)
    q = _quat_mul((math.cos(hy), 0.0, 0.0, math.sin(hy)), _quat_mul((w, x, y, z), tilt))
    out = np.empty(4)
    sign = 1.0 if q[0] >= 0.0 else -1.0
    for i in range(4):
        out[i] = sign * q[i]
    return out


class _Channels(NamedTuple):
    """A `SensorModel`'s per-entry errors of a record, as `_measurement` takes them."""

    offset: np.ndarray  # (RECORD_SIZE,) this episode's constant errors (in place at reset)
    white_std: np.ndarray  # (RECORD_SIZE,) white-noise standard deviations
    encoder_resolution_rad: float  # joint-angle quantum (0: none)


class _Attitude(NamedTuple):
    """The attitude filter's errors at one reading."""

    tilt_rad: np.ndarray  # (2,) slowly varying roll, pitch error
    tilt_bias_rad: np.ndarray  # (2,) constant roll, pitch error from the accelerometer bias
    yaw_error_rad: float


@kernel
def _measurement(record, channels, normals, attitude) -> np.ndarray:
    """``record + offset + std · normals`` with the encoders' rounding, the foot forces' floor
    at 0 and, at `RECORD_QUAT`, the attitude filter's quaternion for the record's true one."""
    channels, attitude = _Channels(*channels), _Attitude(*attitude)
    m = record + channels.offset + channels.white_std * normals
    resolution = channels.encoder_resolution_rad
    if resolution:
        for j in range(RECORD_Q.start, RECORD_Q.stop):
            m[j] = np.rint(m[j] / resolution) * resolution
    for j in range(RECORD_FF.start, RECORD_FF.stop):
        m[j] = max(m[j], 0.0)
    w, x, y, z = record[RECORD_QUAT.start : RECORD_QUAT.stop]
    tilt, bias = attitude.tilt_rad, attitude.tilt_bias_rad
    quat = _estimated_quaternion(w, x, y, z, attitude.yaw_error_rad, tilt[0] + bias[0], tilt[1] + bias[1])
    m[RECORD_QUAT.start : RECORD_QUAT.stop] = quat
    return m


class SensorModel:
    """The per-episode sensor errors of one robot, applied to its true measurements.

    Parameters
    ----------
    profile : the channels' error statistics.
    """

    def __init__(self, profile: SensorProfile):
        self.profile = profile
        p = profile
        std = np.zeros(RECORD_SIZE)
        std[RECORD_Q], std[RECORD_DQ] = p.q_noise_rad, p.dq_noise_radps
        std[RECORD_GYRO], std[RECORD_ACC] = p.gyro_noise_radps, p.acc_noise_mps2
        std[RECORD_FF] = p.foot_force_noise_n
        self._has_white = bool(std.any())
        self._no_noise = np.zeros(RECORD_SIZE)
        self.offset = np.zeros(RECORD_SIZE)
        """Per-episode constant added to the record (gyro and accelerometer bias, foot offsets)."""
        self._channels = (self.offset, std, float(p.encoder_resolution_rad))  # `_Channels`
        self.yaw_rate_radps = 0.0
        """This episode's residual yaw-rate bias of the attitude filter."""
        self.tilt_bias_rad = np.zeros(2)
        """Constant roll/pitch error from the accelerometer bias."""
        self.tilt_rad = np.zeros(2)
        """The attitude filter's current slowly varying roll/pitch error."""
        self._t0_s = 0.0
        self._t_last_s = 0.0

    def reset(self, rng: np.random.Generator, t_s: float = 0.0) -> None:
        """Draw this episode's biases, offsets and drift rate from ``rng`` (start time ``t_s``).

        Only terms with a non-zero standard deviation draw, so a profile without biases
        leaves ``rng`` untouched here.
        """
        p = self.profile
        self.offset[:] = 0.0
        if p.gyro_bias_radps:
            self.offset[RECORD_GYRO] = rng.normal(0.0, p.gyro_bias_radps, 3)
        if p.acc_bias_mps2:
            self.offset[RECORD_ACC] = rng.normal(0.0, p.acc_bias_mps2, 3)
        if p.foot_force_offset_n:
            self.offset[RECORD_FF] = rng.normal(0.0, p.foot_force_offset_n, a1.NUM_LEGS)
        self.yaw_rate_radps = float(rng.normal(0.0, p.yaw_drift_radps)) if p.yaw_drift_radps else 0.0
        bx, by = self.offset[RECORD_ACC][:2]
        self.tilt_bias_rad = np.array([by, -bx]) / GRAVITY_MPS2
        # the filter has run since power-up: start from its stationary distribution
        self.tilt_rad = rng.normal(0.0, p.tilt_error_rad, 2) if p.tilt_error_rad else np.zeros(2)
        self._t0_s = self._t_last_s = float(t_s)

    def yaw_error_rad(self, t_s: float) -> float:
        """The reported heading minus the true one at time ``t_s``."""
        return self.yaw_rate_radps * max(t_s - self._t0_s, 0.0)

    def _advance_tilt(self, t_s: float, normals: np.ndarray | None) -> None:
        """Step the Gauss–Markov roll/pitch error exactly from the last reading to ``t_s``, with
        two standard normals (None where `_tilt_steps` says no step is due)."""
        if normals is not None:
            dt = t_s - self._t_last_s
            a = math.exp(-dt / self.profile.tilt_time_constant_s)
            c = self.profile.tilt_error_rad * math.sqrt(1.0 - a * a)
            # on scalars: the same roundings as the (2,) array expression, without its ~1 µs a step
            (t0, t1), (n0, n1) = self.tilt_rad.tolist(), normals.tolist()
            self.tilt_rad = np.array([a * t0 + c * n0, a * t1 + c * n1])
        self._t_last_s = max(self._t_last_s, t_s)

    def _tilt_steps(self, t_s: float) -> bool:
        return bool(self.profile.tilt_error_rad) and t_s - self._t_last_s > 0.0

    def measure(self, record: np.ndarray, t_s: float, rng: np.random.Generator) -> RobotState:
        """The `RobotState` the A1 reports for the true measurement ``record`` taken at ``t_s``."""
        white, tilt = RECORD_SIZE if self._has_white else 0, 2 if self._tilt_steps(t_s) else 0
        # one draw for both, in the order they were drawn one after the other: white noise first
        drawn = rng.standard_normal(white + tilt) if white + tilt else self._no_noise
        normals = drawn[:RECORD_SIZE] if white else self._no_noise
        self._advance_tilt(t_s, drawn[white:] if tilt else None)
        attitude = (self.tilt_rad, self.tilt_bias_rad, self.yaw_error_rad(t_s))  # `_Attitude`
        m = _measurement(record, self._channels, normals, attitude)
        return RobotState(
            t_s=t_s,
            q=m[RECORD_Q],
            dq=m[RECORD_DQ],
            tau_est=m[RECORD_TAU],
            quat_wxyz=m[RECORD_QUAT],
            gyro_radps=m[RECORD_GYRO],
            acc_mps2=m[RECORD_ACC],
            foot_force_n=m[RECORD_FF],
        )


def record_sources(qadr, vadr, quat_adr, gyro_adr, acc_adr, ff_adr) -> np.ndarray:
    """(RECORD_SIZE, 2) ``(source, index)`` of each record entry, for `record_into`: source 0
    is ``qpos``, 1 ``qvel``, 2 the delivered torque, 3 ``sensordata``."""
    src = np.zeros((RECORD_SIZE, 2), np.int64)
    parts = (
        (RECORD_Q, 0, qadr),
        (RECORD_DQ, 1, vadr),
        (RECORD_TAU, 2, np.arange(a1.NUM_JOINTS)),
        (RECORD_QUAT, 3, quat_adr + np.arange(4)),
        (RECORD_GYRO, 3, gyro_adr + np.arange(3)),
        (RECORD_ACC, 3, acc_adr + np.arange(3)),
        (RECORD_FF, 3, ff_adr),
    )
    for where, source, index in parts:
        src[where, 0] = source
        src[where, 1] = index
    return src


@kernel
def record_into(row, qpos, qvel, tau, sensordata, sources) -> None:
    """One true-measurement record: each entry gathered from its source (`record_sources`)."""
    for i in range(sources.shape[0]):
        source, index = sources[i, 0], sources[i, 1]
        if source == 0:
            row[i] = qpos[index]
        elif source == 1:
            row[i] = qvel[index]
        elif source == 2:
            row[i] = tau[index]
        else:
            row[i] = sensordata[index]
