"""`A1RobotEnv`: the same env API as `A1TerrainEnv`, for a robot with no simulator behind it.

``gym.make("semloco/A1Terrain-v0", robot="udp://HOST:PORT")`` gives this env: the robot is an
`A1UdpRobot` (or any `Robot` passed in), images come from a `Camera` (``camera=``; e.g.
`OpenCvCamera`), and ``info`` carries only what a robot can know — odometry and speed from
the controller's own estimate (`semloco.envs.odometry.Odometry`: ``x_m``, ``y_m`` and
``distance_m`` are the odometry too, beside the ``odom_*`` keys both envs give; not updated
in ``"motor"`` mode, where no estimator runs), no
terrain labels (``terrain`` and ``max_safe_speed_*`` are None; a failure dict has no
``terrain``). Spaces, timing, reward and the shared `EnvConfig` settings (``action_mode``,
``image_size``, ``failure_penalty``, ``max_episode_s``, ``timing``, ``controller_config``) are
those of `A1TerrainEnv`; the simulator's settings are refused, ``trail`` is ignored.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np

from semloco.control import (
    ControllerConfig,
    GaitSelector,
    LocomotionController,
    stand_up_on,
)
from semloco.envs.config import EnvConfig, EnvTiming
from semloco.envs.odometry import Odometry, imu_yaw_rad
from semloco.envs.spaces import action_space, check_action, observation_space, proprio_of, skill_from_action
from semloco.robot import MotorCommand
from semloco.robot.udp.client import A1UdpRobot, RobotLinkError
from semloco.sim.failures import Failure

SHARED_OPTIONS = (
    "action_mode",
    "image_size",
    "failure_penalty",
    "max_episode_s",
    "timing",
    "controller_config",
)
"""The `EnvConfig` settings a robot env uses; ``trail`` is ignored, the others need the simulator."""


class A1RobotEnv(gym.Env):
    """`A1TerrainEnv`'s API over a real (or emulated) robot; see the module docstring."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 3}

    def __init__(
        self,
        robot,
        camera=None,
        *,
        config: EnvConfig | None = None,
        render_mode: str | None = None,
        stand_up_s: float = 1.5,
        **options,
    ):
        cfg = EnvConfig.from_options(
            config, options, also_accepted=("robot", "camera", "config", "render_mode", "stand_up_s")
        )
        sim_only = sorted({*options, *cfg.changed_fields()} - {*SHARED_OPTIONS, "trail"})
        if sim_only:
            raise ValueError(f"options {sim_only} need the simulator; not with robot=")
        self.config = cfg
        self.robot = A1UdpRobot.from_url(robot) if isinstance(robot, str) else robot
        self.camera = camera
        self.action_mode = cfg.action_mode
        self.render_mode = render_mode
        self.timing = cfg.timing or EnvTiming(control_dt_s=self.robot.control_dt_s)
        self.failure_penalty, self.stand_up_s = cfg.failure_penalty, stand_up_s
        self.max_episode_s = cfg.max_episode_s if cfg.max_episode_s is not None else 600.0
        self.controller = LocomotionController(cfg.controller_config or ControllerConfig())
        self.selector = GaitSelector()
        width, height = cfg.image_size
        self.observation_space = observation_space(width, height)
        self.action_space = action_space(cfg.action_mode)
        self._image = np.zeros((height, width, 3), np.uint8)
        self.odometry = Odometry()
        self._proprio = np.zeros(38, np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Stand up from the measured pose (blended), balance, and zero the odometry."""
        super().reset(seed=seed)
        if not stand_up_on(self.robot, self.controller, self.stand_up_s, self.timing.settle_s):
            raise RobotLinkError("stand-up did not finish")
        self._time_s, self._step_energy_j = 0.0, 0.0
        self._failure = None
        obs = self._observation()
        self.odometry.reset(0.0, 0.0, imu_yaw_rad(obs["proprio"]))
        return obs, self._info(0.0, {"progress": 0.0, "failure": 0.0})

    def step(self, action):
        check_action(self.action_space, self.action_mode, action)
        if self._failure is not None:
            raise RuntimeError("step() after a failure: call reset()")
        x0 = float(self.odometry.xy_m[0])
        dt = self._walk(action)
        progress = float(self.odometry.xy_m[0] - x0)
        terms = {"progress": round(progress, 9), "failure": -self.failure_penalty if self._failure else 0.0}
        terminated = self._failure is not None
        truncated = not terminated and self._time_s >= self.max_episode_s
        obs = self._observation() if not terminated else self._blank_observation()
        return obs, float(sum(terms.values())), terminated, truncated, self._info(progress / dt, terms)

    def _walk(self, action) -> float:
        """Run one action's ticks on the robot: the controller (or the raw motor command), the
        odometry, the estimated motor work and the fall check. Sets ``_failure`` on a fall or
        a lost link; returns the step's duration (s)."""
        ticks = 1 if self.action_mode == "motor" else self.timing.ticks_per_skill
        skill = (
            None
            if self.action_mode == "motor"
            else skill_from_action(self.action_mode, action, self.selector)
        )
        dt_s = self.timing.control_dt_s
        self._step_energy_j = 0.0
        tick = 0
        try:
            for tick in range(ticks):
                state = self.robot.read_state()
                # the motors' own estimate of their work, |τ·q̇|·dt (the simulator's is exact)
                self._step_energy_j += float(np.abs(state.tau_est * state.dq).sum()) * dt_s
                if skill is None:
                    cmd = MotorCommand(**{k: np.asarray(action[k], float) for k in action})
                else:
                    cmd = self.controller.step(state, skill)
                self.robot.apply(cmd)
                if skill is None:  # raw motor commands: no estimator runs, so no odometry
                    continue
                self.odometry.advance(self.controller.diagnostics.velocity_world_mps, dt_s)
                if self.controller.diagnostics.height_m < 0.15:
                    reason = "estimated trunk height below 0.15 m"
                    self._failure = self._failure_record("fall", reason, tick + 1)
                    break
        except RobotLinkError as err:  # during `tick`: that many ticks were done
            self._failure = self._failure_record("link", str(err), tick)
        self._time_s += ticks * dt_s
        return ticks * dt_s

    def render(self):
        return self._image.copy() if self.render_mode == "rgb_array" else None

    def close(self):
        self.robot.close()
        if self.camera is not None:
            self.camera.close()

    def _failure_record(self, kind: str, reason: str, ticks_done: int) -> dict:
        t_s = round(self._time_s + ticks_done * self.timing.control_dt_s, 6)
        return Failure(kind, reason, x_m=float(self.odometry.xy_m[0]), t_s=t_s).to_json()

    def _blank_observation(self) -> dict:
        """After a failure: the last image and zero proprioception (the link may be gone)."""
        return {"image": self._image.copy(), "proprio": np.zeros(38, np.float32)}

    def _observation(self) -> dict:
        if self.camera is not None:
            self._image = self.camera.read().rgb
        self._proprio = proprio_of(self.robot.read_state())
        return {"image": self._image.copy(), "proprio": self._proprio.copy()}

    def _info(self, speed: float, terms: dict) -> dict:
        x, y = float(self.odometry.xy_m[0]), float(self.odometry.xy_m[1])
        return {
            "x_m": round(x, 9),
            "y_m": round(y, 9),
            "distance_m": round(x, 9),
            "speed_mps": round(speed, 9),
            "time_s": self._time_s,
            "terrain": None,
            "terrain_ahead": None,
            "max_safe_speed_mps": None,
            "max_safe_speed_ahead_mps": None,
            "failure": self._failure,
            "reward_terms": dict(terms),
            "energy_j": round(self._step_energy_j, 6),
            "odometry": "estimated",
            **self.odometry.info(self._proprio),
            "link": getattr(self.robot, "stats", None) and self.robot.stats.summary(),
        }
