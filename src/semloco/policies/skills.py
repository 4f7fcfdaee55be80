"""The skill policies of the trails: `SkillPolicy` and the fixed, learned, oracle, demonstrator
and user policies (the field's are in `semloco.policies.navigation` and
`semloco.policies.planner`); the steering every policy shares.

Every policy describes itself: `SkillPolicy.needs_image`, `SkillPolicy.privileged`,
`SkillPolicy.image_size` and `SkillPolicy.describe`.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from semloco.control.gait import GaitParams, GaitSelector, Skill
from semloco.demos.demonstrator import DemonstratorConfig, ScriptedDemonstrator
from semloco.envs.odometry import imu_yaw_rad
from semloco.policies.registry import PolicyInfo

SPEED_RANGE_MPS = (0.0, 2.0)
"""Forward speeds the env's ``"skill"`` actions take (m/s); a policy's speed is clipped to it."""

DEFAULT_IMAGE_SIZE = (424, 240)
"""(width, height) of the camera frames a policy without a speed model of its own asks for:
the env's default camera."""


def steer(obs: dict, info: dict, gain_y: float = 0.8, gain_yaw: float = 1.5, limit: float = 0.5) -> float:
    """Yaw rate (rad/s) back to the trail's centre line (y = 0, heading 0), from the odometry.

    Reads ``info["odom_y_m"]`` (0 when absent) and ``info["odom_heading_rad"]`` (when absent,
    e.g. a user's own env: the IMU yaw in ``obs["proprio"]``); never the true ``y_m``.
    """
    heading = info.get("odom_heading_rad")
    heading = imu_yaw_rad(obs["proprio"]) if heading is None else float(heading)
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


def model_image_size(speed_model: Any) -> tuple[int, int]:
    """The (width, height) a speed model reads (its ``image_size``, as a
    `semloco.perception.policy.SpeedPolicy` has); `DEFAULT_IMAGE_SIZE` for a plain function."""
    size = getattr(speed_model, "image_size", None)
    return DEFAULT_IMAGE_SIZE if size is None else (int(size[0]), int(size[1]))


@dataclass
class SkillPolicy(ABC):
    """Base: ``speed_of`` and ``gait_of`` decide; steering is shared. Subclasses override.

    Class attributes, which a subclass sets for itself:

    - ``needs_image``: whether the policy reads ``obs["image"]``; True unless a subclass
      declares otherwise, so a new policy gets camera frames until it says it needs none.
    - ``privileged``: whether it reads the simulator's ground truth (a real robot has none).
    - ``kind``: what `describe` calls a policy built directly (not by `make_policy`).

    ``origin`` is what the policy was built as (`make_policy` and `from_callable` set it);
    None for a policy built directly.
    """

    name: str
    selector: GaitSelector
    needs_image: ClassVar[bool] = True
    privileged: ClassVar[bool] = False
    kind: ClassVar[str] = "custom"
    origin: PolicyInfo | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def image_size(self) -> tuple[int, int]:
        """(width, height) of the camera frames the policy wants."""
        return DEFAULT_IMAGE_SIZE

    def describe(self) -> dict[str, Any]:
        """What the policy is: ``spec``, ``display_name`` (for tables), ``kind``,
        ``privileged``, ``needs_image``, ``checkpoint`` (the digest of the file it was built
        from, "" for none) and ``paper_key`` (its row of the paper's Table 1, or None)."""
        origin = self.origin or PolicyInfo(spec=self.name, kind=self.kind)
        return {
            "spec": origin.spec,
            "display_name": origin.display_name,
            "kind": origin.kind,
            "privileged": self.privileged,
            "needs_image": self.needs_image,
            "checkpoint": origin.checkpoint_digest(),
            "paper_key": origin.paper_key,
        }

    def reset(self, env) -> None:  # noqa: B027  (an optional hook: most policies keep no state)
        """Called after each ``env.reset``."""

    @abstractmethod
    def speed_of(self, obs: dict, info: dict) -> float:
        """Forward speed (m/s) for this skill period."""

    def gait_of(self, speed_mps: float, obs: dict, info: dict) -> GaitParams:
        return self.selector.gait(speed_mps)

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        speed = self.clipped(self.speed_of(obs, info))
        return skill_action(Skill(speed, steer(obs, info), self.gait_of(speed, obs, info)))

    def clipped(self, speed_mps: float) -> float:
        """``speed_mps`` within the env's speed range `SPEED_RANGE_MPS`; the first time a speed
        outside it is asked for, a warning names the policy and the speed."""
        low, high = SPEED_RANGE_MPS
        speed = float(speed_mps)
        if not low <= speed <= high and not getattr(self, "_warned_clip", False):
            self._warned_clip = True
            warnings.warn(
                f"policy {self.name!r} asked for {speed:g} m/s, outside the env's [{low:g}, {high:g}] m/s: "
                "clipped (this warning is given once per policy)",
                stacklevel=3,
            )
        return min(max(speed, low), high)


class FixedSpeed(SkillPolicy):
    needs_image: ClassVar[bool] = False
    kind: ClassVar[str] = "fixed"

    def __init__(self, name: str, speed_mps: float, selector: GaitSelector | None = None):
        super().__init__(name, selector or GaitSelector())
        self.speed_mps = float(speed_mps)

    def speed_of(self, obs, info):
        return self.speed_mps


class LearnedSpeed(SkillPolicy):
    """A camera speed policy (``image -> speed_mps``) used as Fully-Adaptive, Speed-Only or
    Gait-Only (``mode``: one of `MODES`; ``"fully-adaptive"`` is ``"learned"``)."""

    MODES: ClassVar[tuple[str, ...]] = ("learned", "fully-adaptive", "speed-only", "gait-only")

    def speed_of(self, obs, info):
        return float(self.speed_fn(obs["image"]))

    def __init__(
        self,
        name: str,
        speed_fn: Callable[[np.ndarray], float],
        mode: str = "learned",
        selector: GaitSelector | None = None,
    ):
        if mode not in self.MODES:
            raise ValueError(f"mode must be one of {self.MODES}, got {mode!r}")
        super().__init__(name, selector or GaitSelector())
        self.speed_fn, self.mode = speed_fn, mode
        self.last_learned_mps = float("nan")

    @property
    def kind(self) -> str:  # type: ignore[override]  (a learned policy's kind is its mode)
        return self.mode

    @property
    def image_size(self) -> tuple[int, int]:
        return model_image_size(self.speed_fn)

    def __call__(self, obs, info):
        learned = float(self.speed_fn(obs["image"]))
        self.last_learned_mps = learned
        speed = 0.8 if self.mode == "gait-only" else learned
        gait = self.selector.gait(1.0 if self.mode == "speed-only" else learned)
        return skill_action(Skill(self.clipped(speed), steer(obs, info), gait))


class Oracle(SkillPolicy):
    """Privileged speed: the true ``max_safe_speed_mps`` of the class 1 m ahead (from ``info``);
    it steers from the odometry like every policy."""

    needs_image: ClassVar[bool] = False
    privileged: ClassVar[bool] = True
    kind: ClassVar[str] = "oracle"

    def speed_of(self, obs, info):
        return float(info.get("max_safe_speed_ahead_mps", 0.5))


class Demonstrator(SkillPolicy):
    """The scripted demonstrator that recorded the training data. Privileged speed: the
    demonstrator reads the true class ahead of the true ``x_m``; it steers from the odometry
    like every policy (its own steering, from the true ``y_m``, is what `semloco.demos.collect`
    records)."""

    needs_image: ClassVar[bool] = False
    privileged: ClassVar[bool] = True
    kind: ClassVar[str] = "demonstrator"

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
        return self._demo(info["x_m"], info["y_m"], imu_yaw_rad(obs["proprio"]))[0]


class CallableSpeed(LearnedSpeed):
    """A user's ``image -> speed_mps`` function used as Fully-Adaptive: the speed from the
    function, the gait from the selector at that speed (`from_callable`)."""

    @property
    def kind(self) -> str:  # type: ignore[override]
        return "callable"


class CallableSkill(SkillPolicy):
    """A user's ``obs -> Skill`` function (its yaw rate is kept; no added steering)."""

    kind: ClassVar[str] = "callable"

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
    """Wrap ``image -> speed_mps`` (``returns="speed"``, used as Fully-Adaptive) or ``obs -> Skill``.

    The policy describes itself as kind ``"callable"`` named ``name`` (`SkillPolicy.describe`).
    """
    if returns == "speed":
        policy: SkillPolicy = CallableSpeed(name, fn, "learned")
    elif returns == "skill":
        policy = CallableSkill(name, fn)
    else:
        raise ValueError(f"returns must be 'speed' or 'skill', got {returns!r}")
    policy.origin = PolicyInfo(spec=name, kind="callable")
    return policy
