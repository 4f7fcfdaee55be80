"""The env's settings: `EnvTiming` (its clocks) and `EnvConfig` (everything behind ``gym.make``).

``gym.make("semloco/A1Terrain-v0", **kwargs)``, ``make_terrain_env(**kwargs)`` and
``make_terrain_env(config=EnvConfig(...))`` all build the env from one `EnvConfig`; a keyword
that is no field of it is an error that names it (`EnvConfig.from_options`).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semloco.envs.looks import check_looks
from semloco.envs.spaces import ACTION_MODES
from semloco.robot import a1
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.failures import FALL_CHECK_PERIOD_S

if TYPE_CHECKING:
    from semloco.control import ControllerConfig
    from semloco.robot.mujoco_robot import MujocoRobotConfig
    from semloco.terrain.layouts import WorldConfig
    from semloco.terrain.trail import TrailSpec


@dataclass(frozen=True)
class EnvTiming:
    """The env's clocks, declared once: physics in the robot config, control and skill here.

    ``skill_dt_s`` must be a whole number of control ticks (133 × 2.5 ms = 0.3325 s ≈ 3 Hz).
    """

    control_dt_s: float = a1.CONTROL_DT_S
    skill_dt_s: float = 0.3325
    settle_s: float = 0.5

    def __post_init__(self):
        ratio = self.skill_dt_s / self.control_dt_s
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                f"skill_dt_s={self.skill_dt_s} is not a whole number of control_dt_s={self.control_dt_s}"
            )

    @property
    def ticks_per_skill(self) -> int:
        return round(self.skill_dt_s / self.control_dt_s)

    @property
    def fall_check_ticks(self) -> int:
        """Control ticks between two looks for a fall (`FALL_CHECK_PERIOD_S`), and between two
        updates of the world's window of tiles."""
        return max(round(FALL_CHECK_PERIOD_S / self.control_dt_s), 1)


STUCK_MIN_ASKED_MPS = 0.3
"""The stuck rule judges a robot only while its command asks for at least this speed."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything an env is built from (``render_mode`` aside: that is how it is viewed).

    Attributes
    ----------
    trail : trail name (``envs/trails``), terrain name (its course), TOML path, or a `TrailSpec`.
    action_mode : ``"speed"``, ``"skill"`` or ``"motor"``.
    image_size : (width, height) of the front camera, pixels.
    terrain_seed : seeds the world's bumps, texture images and segment variants (fixed for the
        env's lifetime; `semloco.terrain.seeds` names the ranges for demonstrations,
        calibration and evaluation). The ``seed`` of ``reset`` seeds the robot's measurement
        noise (nothing else is random), so the two seeds replay an episode.
    catalogue_path : another terrain catalogue TOML (None: the shipped one).
    failure_penalty : reward subtracted on a failure.
    max_episode_s : time limit (None: the task's, `semloco.envs.tasks`: a trail's length at
        0.25 m/s + 30 s, 600 s on a robot without a trail; twice a field's straight distance at
        0.25 m/s + 30 s).
    stuck_window_s, stuck_progress_m : "stuck" (trapped) is less than ``stuck_progress_m``
        made good (gained along a trail, moved on a field) over ``stuck_window_s`` while asked
        to move (a command of at least
        `STUCK_MIN_ASKED_MPS`, 0.3 m/s). The defaults, 1.5 m in 6 s, call a robot held below 0.25 m/s
        trapped: one rule for every terrain class and policy (a foot caught by deep grass every
        step crawls at 0.15–0.2 m/s; the slowest free walk on the calibrated terrain makes
        0.38 m/s, `docs/terrains.md`).
    timing : the env's clocks (None: `EnvTiming` defaults; on a robot, its control period).
    world_config : geometry of the streamed terrain window (None: `WorldConfig` defaults).
    controller_config : the controller's settings (None: defaults at the env's control rate).
    robot_config : the simulated robot's settings (None: defaults at the env's control rate).
    model_path : A1 MJCF (None: the shipped one).
    camera : render the front camera (False leaves ``image`` black and builds neither the
        renderer nor the terrain textures: physics-only benchmarks and policies that read no
        image; ``env.camera`` still builds them on first use).
    camera_samples : multisampling (MSAA) samples of the front camera's offscreen buffer.
        0 (the default) renders a frame in about half the time of MuJoCo's 4
        samples on a CPU renderer, with images that differ from them by 0.3 grey levels in
        the mean, at edges (`docs/env.md`); 4 gives the images of earlier releases.
    segmentation : also render the front camera's RUGD label image, as ``info["labels"]``
        ((H, W) uint8) — for recording demonstrations; costs a second render per skill period.
    profile : the simulated A1 (`semloco.robot.profiles`): ``"a1"`` (default: the real one's
        motor limits, sensor noise and bias, IMU yaw drift, UDP-link latency) or ``"ideal"``
        (exact sensing, a plain torque clip). A ``robot_config`` carries its own profile.
    looks : how the world looks to the camera (`semloco.envs.looks`): ``"plain"`` (default:
        one light, no shadows, no camera effects; the look of the shipped demonstrations and
        results), ``"train"`` or ``"heldout"`` (drawn from that range of ``envs/appearance.toml``
        by the terrain seed: sun, sky, haze, shadows, texture moods, and the camera's exposure,
        white balance, motion blur, noise and compression). Physics is the same under every look.
    appearance_path : another appearance TOML (None: the shipped one).
    """

    trail: str | Path | TrailSpec = "paper_test_trail"
    action_mode: str = "speed"
    image_size: tuple[int, int] = (424, 240)
    terrain_seed: int = 0
    catalogue_path: str | Path | None = None
    failure_penalty: float = 10.0
    max_episode_s: float | None = None
    stuck_window_s: float = 6.0
    stuck_progress_m: float = 1.5
    timing: EnvTiming | None = None
    world_config: WorldConfig | None = None
    controller_config: ControllerConfig | None = None
    robot_config: MujocoRobotConfig | None = None
    model_path: str | Path | None = None
    camera: bool = True
    camera_samples: int = 0
    segmentation: bool = False
    profile: str = DEFAULT_PROFILE
    looks: str = "plain"
    appearance_path: str | Path | None = None

    def __post_init__(self):
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}")
        size = tuple(_as_int(v) for v in self.image_size)
        if len(size) != 2 or not all(v is not None and v > 0 for v in size):
            raise ValueError(f"image_size must be (width, height) in pixels, got {self.image_size!r}")
        object.__setattr__(self, "image_size", size)
        if _as_int(self.terrain_seed) is None:
            raise ValueError(f"terrain_seed must be an integer, got {self.terrain_seed!r}")
        if not math.isfinite(self.failure_penalty):
            raise ValueError(f"failure_penalty must be finite, got {self.failure_penalty}")
        if self.max_episode_s is not None and not (
            math.isfinite(self.max_episode_s) and self.max_episode_s > 0
        ):
            raise ValueError(f"max_episode_s must be positive (or None), got {self.max_episode_s}")
        if not (math.isfinite(self.stuck_window_s) and self.stuck_window_s > 0):
            raise ValueError(f"stuck_window_s must be positive, got {self.stuck_window_s}")
        if not (math.isfinite(self.stuck_progress_m) and self.stuck_progress_m >= 0):
            raise ValueError(f"stuck_progress_m must be ≥ 0, got {self.stuck_progress_m}")
        if not (isinstance(self.camera_samples, int) and 0 <= self.camera_samples <= 16):
            raise ValueError(f"camera_samples must be an integer in 0...16, got {self.camera_samples!r}")
        robot_profile(self.profile)  # an unknown name fails here, listing the known ones
        check_looks(self.looks)
        explicit = self.robot_config is not None and self.profile != DEFAULT_PROFILE
        if explicit and self.robot_config.profile_name != self.profile:
            raise ValueError(
                f"profile={self.profile!r} differs from robot_config's profile "
                f"{self.robot_config.profile_name!r}; give one of them"
            )
        if self.timing is not None and not isinstance(self.timing, EnvTiming):
            raise ValueError(f"timing must be an EnvTiming, got {type(self.timing).__name__}")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names of the settings, in declaration order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_options(
        cls, config: EnvConfig | None, options: dict[str, Any], also_accepted: tuple[str, ...] = ()
    ) -> EnvConfig:
        """``config`` (default: `EnvConfig()`) with the keyword ``options`` set on it.

        Raises
        ------
        TypeError
            An option is no field of `EnvConfig`; the message names it and lists the accepted
            keywords (the fields and ``also_accepted``, the caller's own).
        """
        unknown = sorted(set(options) - set(cls.field_names()))
        if unknown:
            accepted = ", ".join((*also_accepted, *cls.field_names()))
            raise TypeError(f"unknown env option(s) {', '.join(unknown)}; accepted: {accepted}")
        if config is not None and not isinstance(config, EnvConfig):
            raise TypeError(f"config must be an EnvConfig, got {type(config).__name__}")
        base = config if config is not None else cls()
        return replace(base, **options) if options else base

    def failure_rule(self) -> str:
        """The rule that judges a failure, as a short text: benchmarks key their stored runs
        by it, so a run judged by another rule is walked again, not reused."""
        return (
            f"fall | off_trail or off_field | stuck: < {self.stuck_progress_m:g} m in "
            f"{self.stuck_window_s:g} s when asked for ≥ {STUCK_MIN_ASKED_MPS:g} m/s"
        )

    def changed_fields(self) -> tuple[str, ...]:
        """The names of the settings that differ from the defaults."""
        default = type(self)()
        return tuple(name for name in self.field_names() if getattr(self, name) != getattr(default, name))


def _as_int(value: Any) -> int | None:
    """``value`` as an int when it is an integer of any kind (numpy ones too), else None."""
    if isinstance(value, bool):
        return None
    try:
        return operator.index(value)
    except TypeError:
        return None
