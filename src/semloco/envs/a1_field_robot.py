"""`A1FieldRobotEnv`: `A1FieldEnv`'s API over a real (or emulated) robot.

``gym.make("semloco/A1Field-v0", robot="udp://HOST:PORT", camera=CAMERA, field=NAME)`` gives
this env. The field is the operator's description of the real ground: its start pose (where
the robot is stood up, and which it is told), its goal and ``goal_radius_m``. Everything else
comes from the robot, as in `A1RobotEnv`: images from the `Camera`, proprioception over UDP,
positions from the controller's odometry (`semloco.envs.odometry.Odometry`, in the field's
frame from the start pose).

Spaces, timing and the ``goal`` observation are `A1FieldEnv`'s, so a policy written for the
field env (`semloco.policies.navigation`: the navigator, straight-to-goal) runs here unchanged.
What differs is what a robot cannot know:

- ``x_m``, ``y_m``, ``heading_rad``, ``distance_to_goal_m``, ``path_length_m`` and
  ``speed_mps`` are the odometry's; ``goal_reached`` and the reward's ``progress`` are judged
  from it (the true position is nobody's to read);
- ``terrain``, ``terrain_ahead`` and ``max_safe_speed_*`` are None;
- a failure is a fall by the estimated trunk height or a lost link (`A1RobotEnv`; its ``x_m``
  and ``y_m`` the odometry's), and it ends the episode: nobody but the operator can put a real
  robot back, so ``max_failures`` is 0;
- ``energy_j`` is the motors' own estimate, Σ|τ_est·q̇|·dt.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.envs.a1_field import (
    default_field_episode_s,
    field_observation_space,
    goal_in_body_frame,
    refuse_non_field_options,
)
from semloco.envs.a1_robot import A1RobotEnv
from semloco.envs.config import EnvConfig
from semloco.envs.odometry import imu_yaw_rad
from semloco.envs.spaces import check_action
from semloco.sim.failures import Failure
from semloco.terrain import load_catalogue
from semloco.terrain.field import FieldSpec, load_field


class A1FieldRobotEnv(A1RobotEnv):
    """The field task on a robot; see the module docstring.

    Parameters
    ----------
    robot : a ``udp://HOST:PORT`` URL or a `semloco.robot.Robot`.
    camera : the robot's `semloco.sensors.Camera` (None: a black image).
    field : a shipped field's name, a field TOML path, or a `FieldSpec`: the start pose, the
        goal and its radius on the real ground.
    max_failures : must be 0 (a failure ends the episode on a robot); accepted so that the
        simulator's keyword is not an error by itself.
    config, render_mode, stand_up_s, **options : as `A1RobotEnv`.
    """

    def __init__(
        self,
        robot,
        camera=None,
        *,
        field: str | FieldSpec = "road_around_deep_grass",
        max_failures: int = 0,
        config: EnvConfig | None = None,
        render_mode: str | None = None,
        stand_up_s: float = 1.5,
        **options,
    ):
        if max_failures != 0:
            raise ValueError(
                f"max_failures={max_failures!r}: on a robot a failure ends the episode (the "
                "operator puts it back and calls reset), so max_failures must be 0"
            )
        refuse_non_field_options(options, config)
        self.field = field if isinstance(field, FieldSpec) else load_field(field, load_catalogue())
        super().__init__(
            robot, camera, config=config, render_mode=render_mode, stand_up_s=stand_up_s, **options
        )
        self.max_failures = 0
        if self.config.max_episode_s is None:
            self.max_episode_s = default_field_episode_s(self.field)
        width, height = self.config.image_size
        self.observation_space = field_observation_space(width, height)
        self.failures, self.failure_log = 0, []
        self._path_length_m, self._last_speed_mps = 0.0, 0.0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Stand up, and tell the odometry it stands at the field's start pose (``options``:
        ``x_m``, ``y_m``, ``heading_rad`` where the operator stood it elsewhere)."""
        options = options or {}
        x = float(options.get("x_m", self.field.start_xy_m[0]))
        y = float(options.get("y_m", self.field.start_xy_m[1]))
        heading = float(options.get("heading_rad", self.field.start_heading_rad))
        if not (bool(self.field.contains(x, y)) and math.isfinite(heading)):
            raise ValueError(
                f"start ({x}, {y}) must lie on field {self.field.name!r} (size {self.field.size_m} m), "
                "with a finite heading"
            )
        obs, _ = super().reset(seed=seed)
        self.odometry.reset(x, y, imu_yaw_rad(self._proprio) - heading)
        self.failures, self.failure_log = 0, []
        self._path_length_m, self._last_speed_mps = 0.0, 0.0
        obs = self._with_goal(obs)
        return obs, self._field_info({"progress": 0.0, "failure": 0.0})

    def step(self, action):
        check_action(self.action_space, self.action_mode, action)
        if self._failure is not None:
            raise RuntimeError("step() after a failure: stand the robot up and call reset()")
        before_xy = self.odometry.xy_m.copy()
        before = self._goal_distance_m()
        dt = self._walk(action)
        step_m = float(np.hypot(*(self.odometry.xy_m - before_xy)))
        self._path_length_m += step_m
        self._last_speed_mps = step_m / dt
        failure = self._failure
        after = self._goal_distance_m()
        terms = {"progress": round(before - after, 9), "failure": -self.failure_penalty if failure else 0.0}
        if failure is not None:
            self.failures += 1
            self.failure_log.append(dict(failure))
        terminated = failure is not None or after <= self.field.goal_radius_m
        truncated = not terminated and self._time_s >= self.max_episode_s
        obs = self._observation() if failure is None else self._blank_observation()
        reward = float(sum(terms.values()))
        return self._with_goal(obs), reward, terminated, truncated, self._field_info(terms)

    # --- internals --------------------------------------------------------------------------------
    def _failure_record(self, kind: str, reason: str, ticks_done: int) -> dict:
        t_s = round(self._time_s + ticks_done * self.timing.control_dt_s, 6)
        x, y = (round(float(v), 6) for v in self.odometry.xy_m)
        return Failure(kind, reason, x_m=x, t_s=t_s, y_m=y).to_json()

    def _goal_distance_m(self) -> float:
        return math.dist(self.odometry.xy_m, self.field.goal_xy_m)

    def _with_goal(self, obs: dict) -> dict:
        obs["goal"] = goal_in_body_frame(self.field.goal_xy_m, self.odometry.info(self._proprio))
        return obs

    def _field_info(self, terms: dict) -> dict:
        info = self._info(self._last_speed_mps, terms)
        distance = self._goal_distance_m()
        info.pop("distance_m")  # a trail's key; a field has the distance to the goal
        return {
            **info,
            "heading_rad": info["odom_heading_rad"],
            "distance_to_goal_m": round(distance, 9),
            "goal_reached": self._failure is None and distance <= self.field.goal_radius_m,
            "path_length_m": round(self._path_length_m, 9),
            "failures": self.failures,
            "failure_log": [dict(f) for f in self.failure_log],
        }
