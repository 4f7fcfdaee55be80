"""Skill policies: what chooses the robot's (speed, yaw rate, gait) once per skill period.

A policy is called as ``policy(obs, info) -> action`` with the env's observation and last
``info`` and returns a ``"skill"``-mode action ``[speed_mps, yaw_rate_rps, SF_hz, SH_m, BH_m]``
for `make_terrain_env(action_mode="skill")`. Every policy steers back to the trail's centre line
the same way (as the paper's operator did), from the robot's own estimate: the odometry
``info["odom_y_m"]`` and ``info["odom_heading_rad"]`` (integrated estimated velocity and the
IMU's yaw, `semloco.envs.odometry`), which the env gives on the robot too, never the
simulator's true ``y_m``. Only the speed and gait choices differ:

==================  ===============================  =====================================
name                speed                            gait (SF, SH, BH)
==================  ===============================  =====================================
fixed-slow/-mean/   0.5 / 0.8 / 1.0 / 1.5 m/s         `GaitSelector` at that speed
-medium/-fast
speed-only:CKPT     learned from the camera          fixed: the selector's 1.0 m/s gait
gait-only:CKPT      0.8 m/s                          selector at the learned speed
learned:CKPT        learned (Fully-Adaptive)         selector at the learned speed
oracle              privileged class ahead's         selector
                    ``max_safe_speed_mps``
demonstrator        the scripted demonstrator        selector
==================  ===============================  =====================================

On a field (``semloco/A1Field-v0``) the policies of `semloco.policies.navigation` also
steer: ``straight-to-goal:CKPT`` (learned speed, heading for the goal), ``navigator:CKPT``
(`SpeedMapNavigator`, steering by the learned speed map), the privileged ``field-planner``
(A* over the true field; ``field-planner:SWEEP_JSON`` walks each class at the safe speed of a
sweep that made the fastest progress, `semloco.policies.planner`) and ``planner-route:CKPT``
(the planner's privileged route at the learned speed: what the navigator's route choice is
measured against).

*Privileged* (ground truth a real robot lacks) are only the speed choices of the oracle (the
true class ahead) and the demonstrator (the true class at the true ``x_m``); the other
policies read neither ``x_m``/``y_m`` nor any other privileged key of the env's ``info``.

`make_policy` builds one from such a name; `from_callable` wraps a user's ``image -> speed``
or ``obs -> Skill`` function.

Each policy says whether it reads the camera (`SkillPolicy.needs_image`): the fixed, oracle
and demonstrator policies do not, so the benchmarks build their env with ``camera=False`` and
skip the frame (their ``image`` is then black; the physics does not depend on rendering).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from semloco.control.gait import GaitParams, GaitSelector, Skill
from semloco.demos.demonstrator import DemonstratorConfig, ScriptedDemonstrator, heading_of

PRIVILEGED = ("oracle", "demonstrator", "field-planner", "planner-route")
"""Policies that read the simulator's ground truth (the env's privileged ``info`` keys): the
speed of the oracle and the demonstrator, the route of the field planners (``planner-route`` is
named with its checkpoint, ``planner-route:CKPT``)."""

FIXED_SPEEDS_MPS = {"fixed-slow": 0.5, "fixed-mean": 0.8, "fixed-medium": 1.0, "fixed-fast": 1.5}
LEARNED_KINDS = ("learned", "fully-adaptive", "speed-only", "gait-only")
FIELD_KINDS = ("straight-to-goal", "navigator", "planner-route")
"""Camera policies that steer to a field's goal (`semloco.policies.navigation`)."""
NAMED = (*FIXED_SPEEDS_MPS, "oracle", "demonstrator", "field-planner")


def steer(obs: dict, info: dict, gain_y: float = 0.8, gain_yaw: float = 1.5, limit: float = 0.5) -> float:
    """Yaw rate (rad/s) back to the trail's centre line (y = 0, heading 0), from the odometry.

    Reads ``info["odom_y_m"]`` (0 when absent) and ``info["odom_heading_rad"]`` (when absent,
    e.g. a user's own env: the IMU yaw in ``obs["proprio"]``); never the true ``y_m``.
    """
    heading = info.get("odom_heading_rad")
    heading = heading_of(obs["proprio"]) if heading is None else float(heading)
    return steer_to_centre_line(float(info.get("odom_y_m", 0.0)), heading, gain_y, gain_yaw, limit)


def steer_to_centre_line(
    y_m: float, heading_rad: float, gain_y: float = 0.8, gain_yaw: float = 1.5, limit: float = 0.5
) -> float:
    """The steering law of `steer`: yaw rate (rad/s) from an offset and heading off the centre
    line, whoever measures them (the robot's odometry, or an operator who sees the robot)."""
    yaw = -gain_y * y_m - gain_yaw * heading_rad
    return float(np.clip(yaw, -limit, limit))


def skill_action(skill: Skill) -> np.ndarray:
    g = skill.gait
    return np.array(
        [
            skill.forward_speed_mps,
            skill.yaw_rate_radps,
            g.stepping_frequency_hz,
            g.swing_height_m,
            g.base_height_m,
        ],
        np.float32,
    )


@dataclass
class SkillPolicy(ABC):
    """Base: ``speed_of`` and ``gait_of`` decide; steering is shared. Subclasses override.

    ``needs_image`` (class attribute): whether the policy reads ``obs["image"]``; True unless a
    subclass declares otherwise, so a new policy gets camera frames until it says it needs none.
    """

    name: str
    selector: GaitSelector
    needs_image: ClassVar[bool] = True

    def reset(self, env) -> None:  # noqa: B027  (an optional hook: most policies keep no state)
        """Called after each ``env.reset``."""

    @abstractmethod
    def speed_of(self, obs: dict, info: dict) -> float:
        """Forward speed (m/s) for this skill period."""

    def gait_of(self, speed_mps: float, obs: dict, info: dict) -> GaitParams:
        return self.selector.gait(speed_mps)

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        speed = float(np.clip(self.speed_of(obs, info), 0.0, 2.0))
        return skill_action(Skill(speed, steer(obs, info), self.gait_of(speed, obs, info)))


class FixedSpeed(SkillPolicy):
    needs_image: ClassVar[bool] = False

    def __init__(self, name: str, speed_mps: float, selector: GaitSelector | None = None):
        super().__init__(name, selector or GaitSelector())
        self.speed_mps = float(speed_mps)

    def speed_of(self, obs, info):
        return self.speed_mps


class LearnedSpeed(SkillPolicy):
    """A camera speed policy (``image -> speed_mps``) used as Fully-Adaptive, Speed-Only or Gait-Only."""

    def speed_of(self, obs, info):
        return float(self.speed_fn(obs["image"]))

    def __init__(
        self,
        name: str,
        speed_fn: Callable[[np.ndarray], float],
        mode: str = "learned",
        selector: GaitSelector | None = None,
    ):
        if mode not in LEARNED_KINDS:
            raise ValueError(f"mode must be one of {LEARNED_KINDS}, got {mode!r}")
        super().__init__(name, selector or GaitSelector())
        self.speed_fn, self.mode = speed_fn, mode
        self.last_learned_mps = float("nan")

    def __call__(self, obs, info):
        learned = float(self.speed_fn(obs["image"]))
        self.last_learned_mps = learned
        speed = 0.8 if self.mode == "gait-only" else learned
        gait = self.selector.gait(1.0 if self.mode == "speed-only" else learned)
        return skill_action(Skill(float(np.clip(speed, 0.0, 2.0)), steer(obs, info), gait))


class Oracle(SkillPolicy):
    """Privileged speed: the true ``max_safe_speed_mps`` of the class 1 m ahead (from ``info``);
    it steers from the odometry like every policy."""

    needs_image: ClassVar[bool] = False

    def speed_of(self, obs, info):
        return float(info.get("max_safe_speed_ahead_mps", 0.5))


class Demonstrator(SkillPolicy):
    """The scripted demonstrator that recorded the training data. Privileged speed: the
    demonstrator reads the true class ahead of the true ``x_m``; it steers from the odometry
    like every policy (its own steering, from the true ``y_m``, is what `semloco.demos.collect`
    records)."""

    needs_image: ClassVar[bool] = False

    def __init__(
        self,
        name: str = "demonstrator",
        config: DemonstratorConfig | None = None,
        seed: int = 0,
        selector: GaitSelector | None = None,
    ):
        super().__init__(name, selector or GaitSelector())
        self.config, self.seed, self._demo = config, seed, None

    def reset(self, env) -> None:
        base = env.unwrapped
        self._demo = ScriptedDemonstrator(
            lambda x: base.world.terrain_at(x, 0.0).max_safe_speed_mps,
            base.timing.skill_dt_s,
            self.config,
            seed=self.seed,
            class_at=lambda x: base.world.terrain_at(x, 0.0).name,
        )

    def speed_of(self, obs, info):
        if self._demo is None:
            raise RuntimeError("Demonstrator.reset(env) must be called after env.reset")
        return self._demo(info["x_m"], info["y_m"], heading_of(obs["proprio"]))[0]


class CallableSkill(SkillPolicy):
    """A user's ``obs -> Skill`` function (its yaw rate is kept; no added steering)."""

    def speed_of(self, obs, info):
        return float(self.fn(obs).forward_speed_mps)

    def __init__(self, name: str, fn: Callable[[dict], Skill]):
        super().__init__(name, GaitSelector())
        self.fn = fn

    def __call__(self, obs, info):
        skill = self.fn(obs)
        if not isinstance(skill, Skill):
            raise TypeError(f"policy {self.name!r} returned {type(skill).__name__}, expected a Skill")
        return skill_action(skill)


def from_callable(fn: Callable, name: str = "user", returns: str = "speed") -> SkillPolicy:
    """Wrap ``image -> speed_mps`` (``returns="speed"``, used as Fully-Adaptive) or ``obs -> Skill``."""
    if returns == "speed":
        return LearnedSpeed(name, fn, "learned")
    if returns == "skill":
        return CallableSkill(name, fn)
    raise ValueError(f"returns must be 'speed' or 'skill', got {returns!r}")


def make_policy(spec: str, seed: int = 0, device: str = "cpu") -> SkillPolicy:
    """A policy from its name: ``fixed-slow``…``fixed-fast``, ``fixed:SPEED``, ``oracle``,
    ``demonstrator``, or ``learned:CKPT`` / ``fully-adaptive:CKPT`` / ``speed-only:CKPT`` /
    ``gait-only:CKPT`` (a speed-policy checkpoint); on a field also ``straight-to-goal:CKPT``,
    ``navigator:CKPT``, ``planner-route:CKPT``, ``field-planner`` and
    ``field-planner:SWEEP_JSON``. Checkpoints and sweep reports are read here, so a bad one
    fails before any walking."""
    if spec in FIXED_SPEEDS_MPS:
        return FixedSpeed(spec, FIXED_SPEEDS_MPS[spec])
    if spec == "oracle":
        return Oracle("oracle", GaitSelector())
    if spec == "demonstrator":
        return Demonstrator(seed=seed)
    if spec == "field-planner":
        from semloco.policies.navigation import FieldPlanner

        return FieldPlanner("field-planner", GaitSelector())
    kind, sep, arg = spec.partition(":")
    if sep and kind == "field-planner":
        from semloco.policies.planner import FieldPlanner, class_speeds_from_sweep

        if not arg:
            raise ValueError(f"policy {spec!r}: give a safe-speed sweep report (sweep.json) after ':'")
        return FieldPlanner(spec, GaitSelector(), speeds_mps=class_speeds_from_sweep(arg))
    if sep and kind == "fixed":
        try:
            speed = float(arg)
        except ValueError:
            raise ValueError(f"policy {spec!r}: fixed:SPEED needs a number, got {arg!r}") from None
        if not 0.0 < speed <= 2.0:
            raise ValueError(f"policy {spec!r}: speed must be within (0, 2] m/s")
        return FixedSpeed(spec, speed)
    if sep and kind in (*LEARNED_KINDS, *FIELD_KINDS):
        from semloco.perception.policy import SpeedPolicy

        if not arg:
            raise ValueError(f"policy {spec!r}: give the checkpoint path after ':'")
        speed_policy = SpeedPolicy.from_checkpoint(Path(arg), device=device)
        if kind in FIELD_KINDS:
            from semloco.policies.navigation import PlannerRoute, SpeedMapNavigator, StraightToGoal

            classes = {
                "navigator": SpeedMapNavigator,
                "straight-to-goal": StraightToGoal,
                "planner-route": PlannerRoute,
            }
            return classes[kind](spec, speed_policy)
        return LearnedSpeed(spec, speed_policy, "learned" if kind == "fully-adaptive" else kind)
    raise ValueError(
        f"unknown policy {spec!r}; known: {', '.join(NAMED)}, fixed:SPEED, field-planner:SWEEP_JSON, "
        + ", ".join(f"{k}:CKPT" for k in (*LEARNED_KINDS, *FIELD_KINDS))
    )
