"""`ActuatorModel`: one A1 joint motor as seen at the joint (torque–speed envelope, friction).

The envelope is the piecewise-linear form of published Unitree actuator models
(unitree_rl_lab's ``UnitreeActuator``): torque in the direction of motion is held at
``peak_torque_nm`` (Y1) up to ``corner_speed_radps`` (X1) and falls linearly to zero at
``no_load_speed_radps`` (X2); torque against the motion (braking) is limited to
``braking_torque_nm`` (Y2) at every speed. Isaac Lab's ``DCMotor`` is the case X1 = 0.
Friction is left to MuJoCo's implicit joint terms (`ActuatorModel.set_joint_friction`).
Every number of the ``"a1"`` preset and its source: ``assets/a1/README.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from semloco.jit import kernel
from semloco.robot import a1
from semloco.robot.safety import SafetyLimits, clamped_rows, command_fields, raise_unsafe, sentinels_applied
from semloco.robot.types import MotorCommand
from semloco.robot.udp.wire import KD_SCALE, KP_SCALE, TAU_SCALE


@dataclass(frozen=True)
class ActuatorModel:
    """One A1 joint motor, at the joint (after the gearbox).

    Attributes
    ----------
    peak_torque_nm : Y1, the largest torque in the direction of motion, held up to the corner
        speed; also the limit at rest.
    braking_torque_nm : Y2, the largest torque against the motion, at any speed.
    corner_speed_radps : X1, the speed up to which ``peak_torque_nm`` is available.
    no_load_speed_radps : X2 > X1, where the torque available in the direction of motion
        reaches 0. ``X1 = X2 = inf`` means no torque–speed falloff (a plain clip).
    coulomb_friction_nm : motor + gearbox dry friction; written into MuJoCo's joint
        ``frictionloss`` (replacing the MJCF's); ``None`` keeps the MJCF's value.
    viscous_friction_nms : motor + gearbox viscous friction (Nm·s/rad); written into MuJoCo's
        joint ``damping`` (replacing the MJCF's); ``None`` keeps the MJCF's value.
    wire_quantized : the motor driver sees the gains and feed-forward torque as the A1 wire
        format carries them (``Kp·32``, ``Kd·16``, ``τ·256`` truncated to integers; ``q``,
        ``dq`` as float32), not as the controller computed them.
    """

    peak_torque_nm: float = a1.TORQUE_LIMIT_NM
    braking_torque_nm: float = a1.TORQUE_LIMIT_NM
    corner_speed_radps: float = 9.45
    no_load_speed_radps: float = a1.VELOCITY_LIMIT_RADPS
    coulomb_friction_nm: float | None = 0.2
    viscous_friction_nms: float | None = 0.01
    wire_quantized: bool = True

    def __post_init__(self):
        for name in ("peak_torque_nm", "braking_torque_nm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ActuatorModel.{name} must be finite and > 0, got {value}")
        for name in ("coulomb_friction_nm", "viscous_friction_nms"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"ActuatorModel.{name} must be None or finite and ≥ 0, got {value}")
        x1, x2 = self.corner_speed_radps, self.no_load_speed_radps
        if math.isnan(x1) or x1 < 0:
            raise ValueError(f"ActuatorModel.corner_speed_radps must be ≥ 0, got {x1}")
        if not (x2 > x1 or (math.isinf(x1) and math.isinf(x2))):
            raise ValueError(
                f"ActuatorModel.no_load_speed_radps={x2} must exceed corner_speed_radps={x1} "
                "(both inf for no torque-speed falloff)"
            )

    @property
    def clip_only(self) -> bool:
        """Whether the envelope is a plain symmetric clip (no falloff, Y1 = Y2)."""
        return math.isinf(self.no_load_speed_radps) and self.peak_torque_nm == self.braking_torque_nm

    def aligned_limit_nm(self, speed_radps: np.ndarray | float) -> np.ndarray:
        """Largest torque in the direction of motion at ``|speed_radps|`` (the envelope's upper line).

        ``min(Y1, max(0, Y1 (X2 − |v|) / (X2 − X1)))``; ``Y1`` everywhere without falloff.
        """
        speed = np.abs(np.asarray(speed_radps, float))
        if math.isinf(self.no_load_speed_radps):
            return np.full_like(speed, self.peak_torque_nm)
        slope = self.peak_torque_nm / (self.no_load_speed_radps - self.corner_speed_radps)
        return np.clip(slope * (self.no_load_speed_radps - speed), 0.0, self.peak_torque_nm)

    def delivered_torque(self, tau_nm: np.ndarray, dq_radps: np.ndarray) -> np.ndarray:
        """The torque the motor delivers for a commanded ``tau_nm`` at joint speed ``dq_radps``.

        A convenience over `TorqueEnvelope`, which `MujocoRobot` uses every substep.
        """
        tau = np.asarray(tau_nm, float)
        return TorqueEnvelope(self)(tau.copy(), np.asarray(dq_radps, float), np.empty_like(tau))

    def quantize_command(
        self, q_des: np.ndarray, dq_des: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau_ff: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The motor law's inputs as the motor driver receives them.

        With ``wire_quantized``: ``q_des``/``dq_des`` through float32, ``kp``, ``kd`` and
        ``tau_ff`` truncated to the wire's 1/32, 1/16 and 1/256 steps (idempotent, so a
        command that already crossed `semloco.robot.udp.wire` is unchanged); else unchanged.
        """
        if not self.wire_quantized:
            return q_des, dq_des, kp, kd, tau_ff
        return _wire_quantized(q_des, dq_des, kp, kd, tau_ff)

    def driver_inputs(self, cmd: MotorCommand) -> np.ndarray:
        """A clamped ``cmd`` as the motor drivers receive it: `semloco.robot.safety.effective_targets`,
        then `quantize_command`, in one kernel.

        Returns
        -------
        (5, n) array: rows ``q_des``, ``dq_des``, ``kp``, ``kd``, ``tau_ff`` (`DRIVER_ROWS`;
        `Q_DES_ROW` and following index them).
        """
        return _driver_inputs(cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff, self.wire_quantized)

    def clamped_driver_inputs(self, cmd: MotorCommand, limits: SafetyLimits) -> np.ndarray:
        """`driver_inputs` of `semloco.robot.safety.clamp_command` (``cmd``, ``limits``) in one
        compiled call, without making the clamped command; raises as `clamp_command` does."""
        fields, bounds = command_fields(cmd, limits)
        inputs, safe = _clamped_driver_inputs(fields, bounds, self.wire_quantized)
        if not safe:
            raise_unsafe(cmd)
        return inputs

    def set_joint_friction(self, model, dof_index: np.ndarray) -> None:
        """Write the friction terms into ``model``'s ``dof_frictionloss``/``dof_damping`` at ``dof_index``.

        Replaces (never adds to) the MJCF's values, so friction is counted once; a ``None``
        term keeps the MJCF's. MuJoCo integrates both implicitly (``implicitfast``), stable at
        the 1.25 ms step.
        """
        if self.coulomb_friction_nm is not None:
            model.dof_frictionloss[dof_index] = self.coulomb_friction_nm
        if self.viscous_friction_nms is not None:
            model.dof_damping[dof_index] = self.viscous_friction_nms


DRIVER_ROWS: tuple[str, ...] = ("q_des", "dq_des", "kp", "kd", "tau_ff")
"""The rows of a driver-inputs array (`ActuatorModel.driver_inputs`): the motor law's inputs."""
Q_DES_ROW, DQ_DES_ROW, KP_ROW, KD_ROW, TAU_FF_ROW = range(len(DRIVER_ROWS))


class _EnvelopeLimits(NamedTuple):
    """`TorqueEnvelope`'s numbers, as its kernels take them."""

    no_load_speed_radps: float  # X2
    slope_nms: float  # Y1 / (X2 − X1): torque lost per rad/s beyond the corner
    peak_nm: float  # Y1, capped
    braking_nm: float  # Y2, capped


class TorqueEnvelope:
    """`ActuatorModel`'s envelope, capped at ``torque_limit_nm`` (one per robot).

    Call ``envelope(tau, dq, out)``: ``out`` receives the delivered torque; ``tau`` may be
    overwritten. A plain clip (the ``"ideal"`` preset) runs as two ufuncs, ``np.maximum`` then
    ``np.minimum``.

    Parameters
    ----------
    model : the motor.
    torque_limit_nm : a cap on the torque both ways (a model's actuator ``ctrlrange``); below
        the envelope's peaks it lowers them and leaves the falloff line as it is, so the
        delivered torque is the lower of the envelope's and the cap.
    """

    def __init__(self, model: ActuatorModel, torque_limit_nm: float = math.inf):
        self.model = model
        self._clip_only = model.clip_only
        y1 = float(model.peak_torque_nm)
        self._y1, self._y2 = min(y1, torque_limit_nm), min(float(model.braking_torque_nm), torque_limit_nm)
        self._x2 = float(model.no_load_speed_radps)
        self._slope = 0.0 if self._clip_only else y1 / (self._x2 - model.corner_speed_radps)

    @property
    def max_torque_nm(self) -> float:
        """The largest torque delivered, at any speed either way (Nm)."""
        return max(self._y1, self._y2)

    def __call__(self, tau: np.ndarray, dq: np.ndarray, out: np.ndarray) -> np.ndarray:
        if self._clip_only:
            # two ufuncs instead of `np.clip`, whose Python wrapper costs as much again
            return np.minimum(np.maximum(tau, -self._y2, out=tau), self._y2, out=out)
        _envelope(tau, np.ascontiguousarray(dq, float), self._limits, out)
        return out

    @property
    def _limits(self) -> tuple[float, float, float, float]:
        """The `_EnvelopeLimits` fields."""
        return (self._x2, self._slope, self._y1, self._y2)

    def motor_torque(self, inputs: np.ndarray, q: np.ndarray, dq: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The motor law ``kp (q_des − q) + kd (dq_des − dq) + tau_ff`` of driver ``inputs``
        (`ActuatorModel.driver_inputs`) through the envelope, written into ``out``: what the
        A1's motor driver delivers every physics step."""
        if self._clip_only:
            tau = inputs[KP_ROW] * (inputs[Q_DES_ROW] - q) + inputs[KD_ROW] * (inputs[DQ_DES_ROW] - dq)
            return self(tau + inputs[TAU_FF_ROW], dq, out)
        _motor_law(inputs, q, dq, self._limits, out)
        return out


@kernel
def _driver_inputs(q_des, dq_des, kp, kd, tau_ff, quantized) -> np.ndarray:
    """`ActuatorModel.driver_inputs` on a command's arrays: the (5, n) rows `DRIVER_ROWS`."""
    q, dq, kp_on, kd_on = sentinels_applied(q_des, dq_des, kp, kd)
    if quantized:
        q, dq, kp_on, kd_on, tau_ff = _wire_quantized(q, dq, kp_on, kd_on, tau_ff)
    inputs = np.empty((5, q.shape[0]))
    inputs[Q_DES_ROW], inputs[DQ_DES_ROW], inputs[KP_ROW] = q, dq, kp_on
    inputs[KD_ROW], inputs[TAU_FF_ROW] = kd_on, tau_ff
    return inputs


@kernel
def _clamped_driver_inputs(command, bounds, quantized) -> tuple[np.ndarray, bool]:
    """`ActuatorModel.clamped_driver_inputs`: `clamped_rows`, then `_driver_inputs` of its rows."""
    clamped, safe = clamped_rows(command, bounds)
    inputs = _driver_inputs(clamped[0], command[1], clamped[1], clamped[2], clamped[3], quantized)
    return inputs, safe


@kernel
def _wire_quantized(q_des, dq_des, kp, kd, tau_ff):
    n = q_des.shape[0]
    q, dq, kp_out, kd_out, tau = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for j in range(n):
        q[j] = np.float64(np.float32(q_des[j]))
        dq[j] = np.float64(np.float32(dq_des[j]))
        kp_out[j] = np.trunc(kp[j] * KP_SCALE) / KP_SCALE
        kd_out[j] = np.trunc(kd[j] * KD_SCALE) / KD_SCALE
        tau[j] = np.trunc(tau_ff[j] * TAU_SCALE) / TAU_SCALE
    return q, dq, kp_out, kd_out, tau


@kernel
def _envelope(tau, dq, limits, out) -> None:
    """The delivered torque of each commanded ``tau`` at speed ``dq``, into ``out``."""
    limits = _EnvelopeLimits(*limits)
    for j in range(tau.shape[0]):
        out[j] = _enveloped(tau[j], dq[j], limits)


@kernel
def _motor_law(inputs, q, dq, limits, out) -> None:
    """`TorqueEnvelope.motor_torque`, the envelope not a plain clip."""
    limits = _EnvelopeLimits(*limits)
    q_des, dq_des, kp, kd, tau_ff = (
        inputs[Q_DES_ROW], inputs[DQ_DES_ROW], inputs[KP_ROW], inputs[KD_ROW], inputs[TAU_FF_ROW]
    )  # fmt: skip
    for j in range(q.shape[0]):
        tau = kp[j] * (q_des[j] - q[j]) + kd[j] * (dq_des[j] - dq[j]) + tau_ff[j]
        out[j] = _enveloped(tau, dq[j], limits)


@kernel
def _enveloped(tau, dq, limits) -> float:
    """One joint's delivered torque: aligned with the motion at most
    ``min(Y1, max(0, slope (X2 − |dq|)))``, braking at most ``Y2``."""
    limit = max(min((limits.no_load_speed_radps - abs(dq)) * limits.slope_nms, limits.peak_nm), 0.0)
    # in the frame where the motion is positive (±1, exact): aligned torque ≤ limit,
    # braking torque ≥ -Y2
    sign = math.copysign(1.0, dq)
    return min(max(tau * sign, -limits.braking_nm), limit) * sign


ACTUATOR_PRESETS: dict[str, ActuatorModel] = {
    "a1": ActuatorModel(),
    "ideal": ActuatorModel(
        peak_torque_nm=a1.TORQUE_LIMIT_NM,
        braking_torque_nm=a1.TORQUE_LIMIT_NM,
        corner_speed_radps=math.inf,
        no_load_speed_radps=math.inf,
        coulomb_friction_nm=None,
        viscous_friction_nms=None,
        wire_quantized=False,
    ),
}
"""``"a1"``: the sourced A1 joint motor (the realistic default); ``"ideal"``: a ±33.5 Nm
clip with the MJCF's passive joint terms unchanged."""


@kernel
def absolute_power_w(tau, dq) -> float:
    """``Σ |τ · q̇|``: the motors' mechanical power, counting braking as work too (W)."""
    total = 0.0
    for j in range(tau.shape[0]):
        total += abs(tau[j] * dq[j])
    return total
