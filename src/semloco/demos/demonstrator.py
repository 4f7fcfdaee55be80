"""A scripted demonstrator that chooses speeds the way a careful human operator does.

It reads the privileged class of the ground ahead (where the speed policy's region looks) and
asks for a fraction ``caution`` of that class's ``max_safe_speed_mps`` (a smaller one on the
classes named in ``caution_by_class``). Like a person with a
joystick it reacts late (``reaction_delay_s``), moves the stick smoothly (``stick_rate_mps2``),
is a little noisy (``noise_mps`` white + a slowly wandering ``drift_mps`` bias), and now and
then is over-cautious for a few seconds (``over_caution_*``). It steers back to the trail's
centre line with a proportional yaw-rate law. Every random draw comes from the ``seed``.

It is *privileged*: `semloco.demos.collect` gives it the simulator's true ``x_m`` (where the
class ahead is looked up) and true ``y_m`` (to steer by), as the paper's operator saw the
trail; the policies judged on the benchmarks steer from odometry (`semloco.policies`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS


@dataclass(frozen=True)
class DemonstratorConfig:
    """Parameters of `ScriptedDemonstrator` (defaults: our guess at a careful operator)."""

    caution: float = 0.9
    """Asked speed as a fraction of the ahead class's max safe speed. Set against the paper's
    operator, who walked the test trail in 10 min without a failure, on calibration seeds of
    the test trail: 0.9 (0.7 on gravel and grass) walks it in 10.8 min, 0.8 (0.6) in 11.8 min
    (docs/failures.md, "The operator's pace")."""
    caution_by_class: tuple[tuple[str, float], ...] = (("gravel", 0.7), ("grass", 0.7))
    """``(class, fraction)`` pairs that replace ``caution`` on those classes. The paper's
    operator left "a slightly larger gap between the maximum safety speed and the speed
    selected" on pebble and grass (Sec. 6.4) and stepped "slow and cautious" on heavy pebbles
    (Sec. 1); 0.7 (0.2 below ``caution``) is our reading of "slightly larger", not a figure of
    the paper. Used only when the demonstrator is told the class ahead (``class_at``)."""
    reaction_delay_s: float = 0.6
    """Time from the class ahead changing to the operator starting to react."""
    stick_rate_mps2: float = 0.6
    """Largest change of the commanded speed per second (smooth stick motion)."""
    noise_mps: float = 0.03
    """White noise on each command (std)."""
    drift_mps: float = 0.04
    """Std of a slowly wandering bias (AR(1), time constant ``drift_tau_s``)."""
    drift_tau_s: float = 8.0
    over_caution_rate_hz: float = 0.02
    """How often, on average, an over-cautious spell starts."""
    over_caution_factor: float = 0.75
    """Speed multiplier during a spell."""
    over_caution_s: float = 4.0
    """Length of a spell."""
    steer_gain_y: float = 0.8
    """Yaw rate (rad/s) per metre off the centre line."""
    steer_gain_yaw: float = 1.5
    """Yaw rate (rad/s) per radian of heading error."""
    max_yaw_rate_rps: float = 0.5

    def __post_init__(self):
        for name, fraction in (("default", self.caution), *self.caution_by_class):
            if not 0.1 <= fraction <= 1.5:
                raise ValueError(f"caution ({name}) must be within [0.1, 1.5], got {fraction}")
        for name in ("reaction_delay_s", "stick_rate_mps2", "noise_mps", "drift_mps", "over_caution_s"):
            if getattr(self, name) < 0 or not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite and ≥ 0, got {getattr(self, name)}")

    def caution_for(self, terrain: str | None) -> float:
        """The fraction of the max safe speed asked for on class ``terrain`` (None: default)."""
        return dict(self.caution_by_class).get(terrain, self.caution) if terrain else self.caution


class ScriptedDemonstrator:
    """Chooses (speed_mps, yaw_rate_rps) once per skill period from privileged information.

    Parameters
    ----------
    safe_speed_at : ``x_m -> max_safe_speed_mps`` of the class at trail position ``x_m``
        (for the env: ``lambda x: env.world.terrain_at(x, 0.0).max_safe_speed_mps``).
    dt_s : the skill period (the env's ``timing.skill_dt_s``).
    look_ahead_m : where on the ground it looks (the speed region is about 1 m ahead).
    seed : seeds all randomness.
    class_at : ``x_m -> class name`` at trail position ``x_m``; with it the operator applies
        ``config.caution_by_class``, without it ``config.caution`` everywhere.
    """

    def __init__(
        self,
        safe_speed_at: Callable[[float], float],
        dt_s: float,
        config: DemonstratorConfig | None = None,
        look_ahead_m: float = 1.0,
        seed: int = 0,
        class_at: Callable[[float], str] | None = None,
    ):
        self.cfg = config or DemonstratorConfig()
        self.safe_speed_at, self.dt_s, self.look_ahead_m = safe_speed_at, float(dt_s), look_ahead_m
        self.class_at = class_at
        self.rng = np.random.default_rng(seed)
        self.reset()

    def reset(self) -> None:
        delay = max(0, round(self.cfg.reaction_delay_s / self.dt_s))
        self._seen: deque[float] = deque(maxlen=delay + 1)
        self._stick: float | None = None
        self._bias = 0.0
        self._spell_left_s = 0.0

    def __call__(self, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float]:
        c = self.cfg
        ahead_m = x_m + self.look_ahead_m
        caution = c.caution_for(self.class_at(ahead_m) if self.class_at else None)
        self._seen.append(caution * float(self.safe_speed_at(ahead_m)))
        target = self._seen[0]  # what it saw reaction_delay_s ago
        if self._spell_left_s > 0:
            self._spell_left_s -= self.dt_s
            target *= c.over_caution_factor
        elif self.rng.random() < c.over_caution_rate_hz * self.dt_s:
            self._spell_left_s = c.over_caution_s
        a = math.exp(-self.dt_s / c.drift_tau_s)
        self._bias = a * self._bias + math.sqrt(1 - a * a) * c.drift_mps * self.rng.standard_normal()
        target += self._bias
        if self._stick is None:
            self._stick = target
        step = c.stick_rate_mps2 * self.dt_s
        self._stick += float(np.clip(target - self._stick, -step, step))
        speed = self._stick + c.noise_mps * self.rng.standard_normal()
        yaw = -c.steer_gain_y * y_m - c.steer_gain_yaw * heading_rad
        return (
            float(np.clip(speed, *SPEED_CLIP_MPS)),
            float(np.clip(yaw, -c.max_yaw_rate_rps, c.max_yaw_rate_rps)),
        )
