"""`A1FieldEnv`: the A1 on a field of semantic terrain, asked to reach a goal.

The robot, controller, camera, terrain physics and failure rule are `A1TerrainEnv`'s; the world
is a `semloco.terrain.field_world.FieldWorld` (classes side by side on a plane), and the robot
must steer: the action carries a yaw rate, and the observation tells where the goal is.

Observation (``Dict``): ``image`` and ``proprio`` as `A1TerrainEnv`, plus

=========  ==================================  ==============================================
key        space                               content
=========  ==================================  ==============================================
goal       Box(−inf, inf, (2,), float32)       the goal in the body frame from odometry:
                                               metres ahead and to the left of the robot
=========  ==================================  ==============================================

Action: ``"speed"`` (default) or ``"skill"`` as `A1TerrainEnv` (forward speed and yaw rate,
the gait from the selector or given); ``"motor"`` is refused (a navigation task is steered
by skills).

Reward = ``progress`` (metres the true distance to the goal shrank this step) − the failure
penalty on a failure. The episode is ``terminated`` when the robot's trunk comes within the
field's ``goal_radius_m`` of the goal (``info["goal_reached"]``), or on a failure once
``max_failures`` failures have been put back; it is ``truncated`` after ``max_episode_s``
(default: twice the straight distance at 0.25 m/s, plus 30 s).

Failures are `A1TerrainEnv`'s — a fall, being stuck (moved less than ``stuck_progress_m`` in
``stuck_window_s`` while asked to walk), and ``off_field`` (the trunk within 0.25 m of the
field's edge) — judged by one rule for every policy. Up to ``max_failures`` of them the env
puts the robot back itself, as an operator would: on its feet where it failed (at least 1 m
inside the field), facing the goal, and tells it that pose: the odometry restarts from it, as
on a trail the operator tells the robot where the trail is (a robot trapped in deep grass keeps
stepping, and its leg odometry runs on while it stands still). ``info["failures"]`` and
``info["failure_log"]`` count and list them, as `RecoverFromFailures` does for a trail (do not
wrap this env in it).

The odometry (``odom_x_m``, ``odom_y_m``, ``odom_heading_rad``) is in the field's frame: it
starts at the start pose, which the robot is told. ``info`` also has the privileged keys
``x_m``, ``y_m``, ``heading_rad``, ``distance_to_goal_m``, ``path_length_m`` (the true trunk
path so far), ``terrain``, ``terrain_ahead`` (1 m ahead along the true heading) and their
``max_safe_speed_*``; ``goal_reached`` and ``failure`` are the judge's.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from gymnasium import spaces

from semloco.envs.a1_terrain import LOOK_AHEAD_M, A1TerrainEnv, _yaw_of
from semloco.envs.config import STUCK_MIN_ASKED_MPS, EnvConfig
from semloco.envs.odometry import quat_yaw_rad
from semloco.envs.spaces import check_action, observation_space, skill_from_action
from semloco.robot import RobotState
from semloco.sim.failures import Failure
from semloco.terrain.field import FieldSpec, load_field
from semloco.terrain.field_world import FieldWorld, FieldWorldConfig

PRIVILEGED_INFO_KEYS = (
    "x_m", "y_m", "heading_rad", "distance_to_goal_m", "goal_reached", "path_length_m", "speed_mps",
    "terrain", "terrain_ahead", "max_safe_speed_mps", "max_safe_speed_ahead_mps", "failure", "failures",
    "failure_log", "energy_j", "reward_terms", "labels",
)  # fmt: skip
"""``info`` keys a real robot would not have (the simulator's truth and the judge's verdicts);
a policy meant for the robot reads none of them (``odom_*`` and ``time_s`` it may)."""

EDGE_MARGIN_M = 0.25
"""The trunk this close to the field's edge has walked off it (``off_field``)."""

PUT_BACK_MARGIN_M = 1.0
"""A robot is put back at least this far inside the field."""

_TRAIL_ONLY = ("trail", "world_config")


def field_observation_space(width: int, height: int) -> spaces.Dict:
    """`A1TerrainEnv`'s ``image`` and ``proprio``, and ``goal`` (2,) float32."""
    base = observation_space(width, height)
    return spaces.Dict({**base.spaces, "goal": spaces.Box(-np.inf, np.inf, (2,), np.float32)})


def goal_in_body_frame(goal_xy_m, odom: dict) -> np.ndarray:
    """The ``goal`` observation: ``goal_xy_m`` (field frame) seen from the odometry's pose
    (``odom_x_m``, ``odom_y_m``, ``odom_heading_rad``), as (ahead, left) float32 metres."""
    dx = goal_xy_m[0] - odom["odom_x_m"]
    dy = goal_xy_m[1] - odom["odom_y_m"]
    c, s = math.cos(odom["odom_heading_rad"]), math.sin(odom["odom_heading_rad"])
    return np.array([c * dx + s * dy, -s * dx + c * dy], np.float32)


def default_field_episode_s(field: FieldSpec) -> float:
    """The default time limit: twice the straight distance to the goal at 0.25 m/s, plus 30 s."""
    return 2.0 * math.dist(field.start_xy_m, field.goal_xy_m) / 0.25 + 30.0


def refuse_non_field_options(options: dict, config: EnvConfig | None) -> None:
    """Refuse, by name, the trail's options and the motor action mode (sim and robot alike)."""
    trail_only = sorted(set(options) & set(_TRAIL_ONLY))
    if trail_only:
        raise TypeError(f"{', '.join(trail_only)} belong to trails; a field env takes field=")
    if options.get("action_mode", config.action_mode if config else "speed") == "motor":
        raise ValueError("a field env is steered by skills: action_mode must be 'speed' or 'skill'")


class A1FieldEnv(A1TerrainEnv):
    """The A1 on a field, asked to reach its goal (see the module docstring for the spaces).

    Parameters
    ----------
    field : a shipped field's name, a field TOML path, or a `FieldSpec`.
    max_failures : failures the env puts back before one terminates the episode.
    field_world : geometry of the streamed window (None: `FieldWorldConfig` defaults).
    config, render_mode, **options : as `A1TerrainEnv` (every `EnvConfig` field but ``trail``
        and ``world_config``, which belong to trails).
    """

    def __init__(
        self,
        *,
        field: str | Path | FieldSpec = "road_around_deep_grass",
        max_failures: int = 10,
        field_world: FieldWorldConfig | None = None,
        config: EnvConfig | None = None,
        render_mode: str | None = None,
        **options,
    ):
        refuse_non_field_options(options, config)
        if not (isinstance(max_failures, int) and max_failures >= 0):
            raise ValueError(f"max_failures must be an integer ≥ 0, got {max_failures!r}")
        self._field_arg, self._field_world_config = field, field_world
        self.max_failures = max_failures
        super().__init__(config=config, render_mode=render_mode, **options)
        width, height = self.config.image_size
        self.observation_space = field_observation_space(width, height)
        self.failures, self.failure_log = 0, []
        self._last_xy = np.array(self.field.start_xy_m)
        self._path_length_m = 0.0

    # --- the layout ----------------------------------------------------------------------------
    def _make_world(self, cfg: EnvConfig) -> FieldWorld:
        field = self._field_arg
        self.field = field if isinstance(field, FieldSpec) else load_field(field, self.catalogue)
        return FieldWorld(
            self.field,
            self.catalogue,
            seed=cfg.terrain_seed,
            config=self._field_world_config,
            model_path=cfg.model_path,
            textures=bool(cfg.camera),
        )

    def _default_max_episode_s(self) -> float:
        return default_field_episode_s(self.field)

    def _stream_world(self) -> None:
        self.world.update(float(self.robot.data.qpos[0]), float(self.robot.data.qpos[1]))

    # --- gym API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Stand the robot at the field's start (``options``: ``x_m``, ``y_m``, ``heading_rad``
        to start elsewhere) and settle; the odometry starts from that pose."""
        super(A1TerrainEnv, self).reset(seed=seed)
        self.robot.rng = np.random.default_rng(self.np_random.integers(2**63))
        options = options or {}
        x = float(options.get("x_m", self.field.start_xy_m[0]))
        y = float(options.get("y_m", self.field.start_xy_m[1]))
        heading = float(options.get("heading_rad", self.field.start_heading_rad))
        if not (bool(self.field.contains(x, y, PUT_BACK_MARGIN_M)) and math.isfinite(heading)):
            raise ValueError(
                f"start ({x}, {y}) must lie {PUT_BACK_MARGIN_M} m inside field {self.field.name!r} "
                f"(size {self.field.size_m} m), with a finite heading"
            )
        placed = self._place_on_field(x, y, heading)
        # the odometry's frame is the field's: heading 0 along +x, from the pose it was told
        self.odometry.reset(x, y, _yaw_of(placed) - heading)
        self._time_s, self._step_energy_j = 0.0, 0.0
        self._progress_log = [(0.0, x, y)]
        self._last_xy = np.array([x, y])
        self._path_length_m = 0.0
        self._failure = None
        self.failures, self.failure_log = 0, []
        obs = self._observation(render=True)
        return obs, self._info(speed=0.0, terms={"progress": 0.0, "failure": 0.0})

    def step(self, action):
        check_action(self.action_space, self.action_mode, action)
        if self._failure is not None:
            raise RuntimeError("step() after the last failure the budget allows: call reset()")
        before = self._goal_distance_m()
        self._run_ticks(
            self.timing.ticks_per_skill, skill=skill_from_action(self.action_mode, action, self.selector)
        )
        xy = self.robot.data.qpos[:2].copy()
        step_m = float(np.hypot(*(xy - self._last_xy)))
        self._path_length_m += step_m
        self._last_xy = xy
        speed = step_m / (self.timing.control_dt_s * self.timing.ticks_per_skill)
        failure = self._failure or self._check_failure(action)
        after = self._goal_distance_m()
        terms = {"progress": round(before - after, 9), "failure": -self.failure_penalty if failure else 0.0}
        terminated = failure is None and after <= self.field.goal_radius_m
        if failure is not None:
            self.failures += 1
            self.failure_log.append(dict(failure))
            self._failure = failure
            if self.failures <= self.max_failures:
                self.recover()
            else:
                terminated = True
        truncated = not terminated and self._time_s >= self.max_episode_s
        obs = self._observation(render=True)
        info = self._info(speed=speed, terms=terms, failure=failure)
        return obs, float(sum(terms.values())), terminated, truncated, info

    def recover(self) -> tuple[dict, dict]:
        """Put the robot back on its feet where it failed (`PUT_BACK_MARGIN_M` inside the field),
        facing the goal, and tell it that pose (the odometry restarts from it). Returns the
        observation and the ``odom_*`` keys."""
        sx, sy = self.field.size_m
        m = PUT_BACK_MARGIN_M
        x = min(max(float(self.robot.data.qpos[0]), m), sx - m)
        y = min(max(float(self.robot.data.qpos[1]), m), sy - m)
        gx, gy = self.field.goal_xy_m
        heading = math.atan2(gy - y, gx - x)
        placed = self._place_on_field(x, y, heading)
        # the operator who put it back tells it where it stands, as on a trail
        self.odometry.reset(x, y, _yaw_of(placed) - heading)
        self._failure = None
        self._last_xy = np.array([x, y])
        self._progress_log = [(self._time_s, x, y)]
        obs = self._observation(render=True)
        return obs, self.odometry.info(self._proprio)

    # --- internals --------------------------------------------------------------------------------
    def _place_on_field(self, x: float, y: float, heading: float) -> RobotState:
        """Stand the robot at (x, y) facing ``heading`` and settle; the last state read."""
        self.world.reset(x, y)
        ground = float(
            self.world.ground_height([x - 0.2, x, x + 0.2, x, x], [y, y, y, y - 0.2, y + 0.2]).max()
        )
        return self._stand_at((x, y, ground + 0.29), heading)

    def _goal_distance_m(self) -> float:
        x, y = float(self.robot.data.qpos[0]), float(self.robot.data.qpos[1])
        return math.dist((x, y), self.field.goal_xy_m)

    def _check_failure(self, action) -> dict | None:
        x, y = float(self.robot.data.qpos[0]), float(self.robot.data.qpos[1])
        if not bool(self.field.contains(x, y, EDGE_MARGIN_M)):
            return self._failure_record(
                "off_field", f"walked off the field at ({x:.2f}, {y:.2f}) m", x, self._time_s
            )
        self._progress_log.append((self._time_s, x, y))
        asked = float(np.asarray(action, float)[0]) >= STUCK_MIN_ASKED_MPS
        while self._progress_log and self._progress_log[0][0] < self._time_s - self.stuck_window_s:
            t0, x0, y0 = self._progress_log.pop(0)
            moved = math.dist((x, y), (x0, y0))
            if asked and self._time_s - t0 >= self.stuck_window_s and moved < self.stuck_progress_m:
                reason = f"moved {moved:.2f} m in {self.stuck_window_s:.0f} s"
                return self._failure_record("stuck", reason, x, self._time_s)
        return None

    def _failure_record(
        self, kind: str, reason: str, x_m: float, t_s: float, cause: str | None = None
    ) -> dict:
        y_m = float(self.robot.data.qpos[1])
        terrain = self.world.terrain_at(x_m, y_m).name
        return Failure(
            kind,
            reason,
            x_m=round(x_m, 6),
            t_s=round(t_s, 6),
            terrain=terrain,
            cause=cause,
            y_m=round(y_m, 6),
        ).to_json()

    def _observation(self, render: bool) -> dict:
        obs = super()._observation(render)
        obs["goal"] = goal_in_body_frame(self.field.goal_xy_m, self.odometry.info(self._proprio))
        return obs

    def _info(self, speed: float, terms: dict, failure: dict | None = None) -> dict:
        x, y = round(float(self.robot.data.qpos[0]), 9), round(float(self.robot.data.qpos[1]), 9)
        heading = quat_yaw_rad(self.robot.data.qpos[3:7])
        ahead_x, ahead_y = x + LOOK_AHEAD_M * math.cos(heading), y + LOOK_AHEAD_M * math.sin(heading)
        here, ahead = self.world.terrain_at(x, y), self.world.terrain_at(ahead_x, ahead_y)
        distance = self._goal_distance_m()
        return {
            "x_m": x,
            "y_m": y,
            "heading_rad": round(heading, 9),
            "distance_to_goal_m": round(distance, 9),
            "goal_reached": failure is None and distance <= self.field.goal_radius_m,
            "path_length_m": round(self._path_length_m, 9),
            "speed_mps": round(speed, 9),
            "time_s": self._time_s,
            "terrain": here.name,
            "terrain_ahead": ahead.name,
            "max_safe_speed_mps": here.max_safe_speed_mps,
            "max_safe_speed_ahead_mps": ahead.max_safe_speed_mps,
            "failure": failure,
            "failures": self.failures,
            "failure_log": [dict(f) for f in self.failure_log],
            "energy_j": round(self._step_energy_j, 6),
            "reward_terms": dict(terms),
            **self.odometry.info(self._proprio),
            **({"labels": self._labels.copy()} if self._segmentation else {}),
        }
