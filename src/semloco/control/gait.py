"""Gaits: the paper's speed-based gait selector and the phase-based trot scheduler."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from semloco.jit import kernel
from semloco.robot.a1 import NUM_LEGS


def _check_finite(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f"{owner}.{name} must be finite, got {value}")


@dataclass(frozen=True)
class GaitParams:
    """A trot gait (paper §5).

    Attributes
    ----------
    stepping_frequency_hz : SF, locomotion cycles per second.
    swing_height_m : SH, peak foot clearance during swing.
    base_height_m : BH, desired trunk height above the ground.
    """

    stepping_frequency_hz: float
    swing_height_m: float
    base_height_m: float

    def __post_init__(self):
        _check_finite(
            "GaitParams",
            stepping_frequency_hz=self.stepping_frequency_hz,
            swing_height_m=self.swing_height_m,
            base_height_m=self.base_height_m,
        )
        if not 0.5 <= self.stepping_frequency_hz <= 6.0:
            raise ValueError(
                f"GaitParams.stepping_frequency_hz={self.stepping_frequency_hz} outside [0.5, 6] Hz"
            )
        if not 0.02 <= self.swing_height_m <= 0.25:
            raise ValueError(f"GaitParams.swing_height_m={self.swing_height_m} outside [0.02, 0.25] m")
        if not 0.18 <= self.base_height_m <= 0.34:
            raise ValueError(f"GaitParams.base_height_m={self.base_height_m} outside [0.18, 0.34] m")


SPEED_CLIP_MPS = (0.5, 2.0)
"""Forward speeds (m/s) a speed policy may command: the learned policy's region mean is clipped
to this range, and the demonstrators and teleoperation stay within it."""


@dataclass(frozen=True)
class Skill:
    """What the skill policy asks of the locomotion controller.

    Attributes
    ----------
    forward_speed_mps : desired forward speed in the heading direction.
    yaw_rate_radps : desired turning rate (left positive).
    gait : the trot gait to use.
    """

    forward_speed_mps: float
    yaw_rate_radps: float
    gait: GaitParams

    def __post_init__(self):
        _check_finite("Skill", forward_speed_mps=self.forward_speed_mps, yaw_rate_radps=self.yaw_rate_radps)
        if abs(self.forward_speed_mps) > 3.0:
            raise ValueError(f"Skill.forward_speed_mps={self.forward_speed_mps} beyond ±3 m/s")
        if abs(self.yaw_rate_radps) > 3.0:
            raise ValueError(f"Skill.yaw_rate_radps={self.yaw_rate_radps} beyond ±3 rad/s")


@dataclass(frozen=True)
class GaitSelector:
    """Speed → gait, linear between the paper's two anchor gaits (paper §5, Fig. 3).

    ``SF = 2.8 + 0.7 (v − 0.5)``, ``SH = 0.16 − 0.04 (v − 0.5)``, ``BH = 0.29 − 0.02 (v − 0.5)``
    with ``v`` clipped to ``[min_speed_mps, max_speed_mps] = [0.5, 1.5]``.
    """

    min_speed_mps: float = 0.5
    max_speed_mps: float = 1.5
    slow_gait: GaitParams = field(default_factory=lambda: GaitParams(2.8, 0.16, 0.29))
    fast_gait: GaitParams = field(default_factory=lambda: GaitParams(3.5, 0.12, 0.27))

    def gait(self, speed_mps: float) -> GaitParams:
        """The gait for a desired forward speed (m/s)."""
        _check_finite("GaitSelector.gait", speed_mps=speed_mps)
        v = min(max(speed_mps, self.min_speed_mps), self.max_speed_mps)
        w = (v - self.min_speed_mps) / (self.max_speed_mps - self.min_speed_mps)
        a, b = self.slow_gait, self.fast_gait
        return GaitParams(
            stepping_frequency_hz=a.stepping_frequency_hz
            + w * (b.stepping_frequency_hz - a.stepping_frequency_hz),
            swing_height_m=a.swing_height_m + w * (b.swing_height_m - a.swing_height_m),
            base_height_m=a.base_height_m + w * (b.base_height_m - a.base_height_m),
        )

    def skill(self, speed_mps: float, yaw_rate_radps: float = 0.0) -> Skill:
        """A full skill: the speed as asked, with the selector's gait for it."""
        return Skill(forward_speed_mps=speed_mps, yaw_rate_radps=yaw_rate_radps, gait=self.gait(speed_mps))


class LegMode(IntEnum):
    """Contact state of one leg as the controller treats it."""

    SWING = 0
    STANCE = 1
    EARLY_CONTACT = 2  # scheduled swing, but touched down late in the swing: held as stance
    LOST_CONTACT = 3  # scheduled stance, but no ground yet: keeps reaching down


_SWING, _STANCE, _EARLY, _LOST = (int(m) for m in LegMode)

TROT_OFFSETS_RAD = np.array([0.0, np.pi, np.pi, 0.0])
"""Phase of each leg relative to FR in a trot: FL = RR = FR + π, RL = FR (paper App. A)."""


@dataclass(frozen=True)
class SchedulerConfig:
    """Contact-detection settings of `TrotScheduler`.

    Attributes
    ----------
    contact_force_n : foot-force reading above which a foot counts as touching down.
    early_contact_after : swing progress after which a touchdown ends the swing early.
    lost_contact_before : stance progress until which a foot without contact keeps reaching
        down instead of being loaded by the MPC.
    contact_lost_after_s : a loaded leg whose sensor has read no contact for this long has
        lost its ground (a foot rolled off a stone, or the ground under it lower than the leg
        reaches): it is unloaded and reaches down (`LegMode.LOST_CONTACT`) until it reads
        contact again, so the MPC plans with the feet that carry. ``math.inf`` (``inf`` in
        TOML) switches it off: a leg that touched down stays loaded to the end of its stance.
    """

    contact_force_n: float = 12.0
    early_contact_after: float = 0.6
    lost_contact_before: float = 0.5
    contact_lost_after_s: float = 0.025

    def __post_init__(self) -> None:
        if not self.contact_lost_after_s > 0.0:
            lost = self.contact_lost_after_s
            raise ValueError(f"contact_lost_after_s must be positive (inf: off), got {lost}")


class TrotScheduler:
    """Phase-based trot contact scheduler (paper App. A).

    ``φ_FR ← φ_FR + 2π·SF·Δt``; the other legs follow `TROT_OFFSETS_RAD`. A leg swings while
    its phase is in ``[0, π)`` and stands in ``[π, 2π)``. Measured contact refines this:
    an early touchdown late in swing is held as stance (`LegMode.EARLY_CONTACT`), and a leg
    that should stand but has not touched down keeps reaching for the ground
    (`LegMode.LOST_CONTACT`) until it does or half the stance has passed; a leg that stood
    but reads no contact for ``contact_lost_after_s`` reaches again until it reads one.
    """

    def __init__(self, config: SchedulerConfig | None = None, initial_phase_rad: float = 0.0):
        self.config = config or SchedulerConfig()
        cfg = self.config  # the refinement's settings as its kernel takes them, once
        self._settings = (cfg.early_contact_after, cfg.lost_contact_before, float(cfg.contact_lost_after_s))
        self.phase_fr_rad = float(initial_phase_rad)
        self.modes = np.full(NUM_LEGS, _STANCE)
        self._touched = np.ones(NUM_LEGS, bool)  # touched down since this phase began
        self._quiet_s = np.zeros(NUM_LEGS)  # how long each sensor has read no contact
        self.reset(initial_phase_rad)

    def _set_phase(self, phase_fr_rad: float) -> None:
        self.phase_fr_rad = float(phase_fr_rad) % (2.0 * np.pi)
        phases = _leg_phases(self.phase_fr_rad)
        self._phases, self._progress = phases[0], phases[1]

    def reset(self, phase_rad: float = 0.0) -> None:
        self._set_phase(phase_rad)
        self.modes[:] = _STANCE
        # standing legs have ground; legs that start in swing have yet to touch down
        self._touched[:] = self.scheduled_stance(self._phases)
        self._quiet_s[:] = 0.0

    def phases(self, phase_fr_rad: float | np.ndarray | None = None) -> np.ndarray:
        """Leg phases in ``[0, 2π)`` (shape (4,), or (..., 4) for an array of FR phases)."""
        if phase_fr_rad is None:
            return self._phases
        return (np.asarray(phase_fr_rad)[..., None] + TROT_OFFSETS_RAD) % (2.0 * np.pi)

    @staticmethod
    def scheduled_stance(phases: np.ndarray) -> np.ndarray:
        """Boolean stance flags for the given phases (stance when ``φ ≥ π``)."""
        return phases >= np.pi

    def progress(self) -> np.ndarray:
        """Progress in ``[0, 1)`` of each leg through its current swing or stance half."""
        return self._progress

    def predicted_stance(self, dt_s: float, steps: int, frequency_hz: float) -> np.ndarray:
        """Scheduled stance flags ``(steps, 4)`` at ``t + k·dt_s``, ``k = 0..steps-1``.

        Row 0 is replaced by the current contact-refined modes.
        """
        return _predicted_stance(self.phase_fr_rad, float(frequency_hz), float(dt_s), int(steps), self.modes)

    def in_contact_modes(self) -> np.ndarray:
        """Legs the stance controller should load now."""
        return loaded_legs(self.modes)

    def update(self, dt_s: float, frequency_hz: float, foot_contact: np.ndarray) -> np.ndarray:
        """Advance the phase by one control period and refine modes with measured contact.

        Returns the new `LegMode` per leg; ``lift_off`` and ``touch_down`` events can be read
        by comparing with the previous modes.
        """
        return self.advance(dt_s, frequency_hz, foot_contact)[0]

    def advance(
        self, dt_s: float, frequency_hz: float, foot_contact: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """`update` and `in_contact_modes` of the new modes, in one compiled call: the new
        `LegMode` per leg and the legs the MPC loads (arrays of their own)."""
        self.phase_fr_rad = float(self.phase_fr_rad + 2.0 * np.pi * frequency_hz * dt_s) % (2.0 * np.pi)
        phases, modes, loaded = _advanced(
            self._phases, self.phase_fr_rad, np.asarray(foot_contact, bool), self._touched,
            self._quiet_s, float(dt_s), self._settings,
        )  # fmt: skip
        self._phases, self._progress = phases[0], phases[1]
        self.modes = modes[0]
        return modes[1], loaded


@kernel
def is_loaded(mode: int) -> bool:
    """Whether a leg in ``mode`` is loaded by the MPC: in stance or in early contact."""
    return mode in (_STANCE, _EARLY)


@kernel
def loaded_legs(modes: np.ndarray) -> np.ndarray:
    """`is_loaded` of each leg's mode."""
    loaded = np.empty(modes.shape[0], np.bool_)
    for leg in range(modes.shape[0]):
        loaded[leg] = is_loaded(modes[leg])
    return loaded


@kernel
def _leg_phase(phase_fr_rad: float, leg: int) -> float:
    return (phase_fr_rad + TROT_OFFSETS_RAD[leg]) % (2.0 * np.pi)


@kernel
def _leg_phases(phase_fr_rad: float) -> np.ndarray:
    """Each leg's phase in ``[0, 2π)`` (row 0) and its progress through the current half
    (row 1)."""
    phases = np.empty((2, 4))
    for leg in range(4):
        phases[0, leg] = _leg_phase(phase_fr_rad, leg)
        phases[1, leg] = (phases[0, leg] % np.pi) / np.pi
    return phases


@kernel
def _predicted_stance(phase_fr_rad, frequency_hz, dt_s, steps, modes) -> np.ndarray:
    stance = np.empty((steps, 4), np.bool_)
    for k in range(steps):
        fr = phase_fr_rad + 2.0 * np.pi * frequency_hz * dt_s * k
        for leg in range(4):
            stance[k, leg] = _leg_phase(fr, leg) >= np.pi
    for leg in range(4):  # row 0: the contact-refined modes of now
        stance[0, leg] = is_loaded(modes[leg])
    return stance


@kernel
def _advanced(old_phases, phase_fr_rad, contact, touched, quiet_s, dt_s, settings):
    """`TrotScheduler.advance`: the leg phases and progress (`_leg_phases`), the refined modes
    twice (rows 0 and 1: the scheduler's own and the caller's) and the loaded legs.
    ``settings``: early-contact progress, lost-contact progress, contact-lost time."""
    before = np.empty(4, np.bool_)
    for leg in range(4):
        before[leg] = old_phases[leg] >= np.pi
        quiet_s[leg] = 0.0 if contact[leg] else quiet_s[leg] + dt_s
    phases = _leg_phases(phase_fr_rad)
    modes = np.empty((2, 4), np.int64)
    modes[0] = _refine_modes(before, phases[0], phases[1], contact, touched, quiet_s, settings)
    modes[1] = modes[0]
    return phases, modes, loaded_legs(modes[0])


@kernel
def _refine_modes(before, phases, progress, contact, touched, quiet_s, settings) -> np.ndarray:
    """`TrotScheduler.update`'s modes from the scheduled stance and measured contact; updates
    ``touched`` in place."""
    early_after, lost_before, lost_after_s = settings
    modes = np.empty(4, np.int64)
    for leg in range(4):
        stance = phases[leg] >= np.pi
        if stance != before[leg]:
            touched[leg] = False
        # a swinging foot only counts as touching down late in the swing: right after
        # lift-off its force sensor still reads the load it just carried
        if contact[leg] and (stance or progress[leg] > early_after):
            touched[leg] = True
        if stance:
            if not touched[leg]:
                modes[leg] = _LOST if progress[leg] < lost_before else _STANCE
            else:
                modes[leg] = _LOST if quiet_s[leg] >= lost_after_s else _STANCE
        else:
            held = touched[leg] and progress[leg] > early_after and quiet_s[leg] < lost_after_s
            modes[leg] = _EARLY if held else _SWING
    return modes
