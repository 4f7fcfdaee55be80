"""`A1TerrainEnv`: the A1 on a semantic-terrain trail, seen through its front camera.

Observation (``Dict``)

=========  ==================  =======================================================
key        space               content
=========  ==================  =======================================================
image      Box(0, 255, (H, W, 3), uint8)   front camera RGB (424×240 by default)
proprio    Box(−inf, inf, (38,), float32)  what the A1 measures: q (12, rad), q̇ (12, rad/s),
                                           IMU quaternion w,x,y,z (4), gyro (3, rad/s),
                                           accelerometer (3, m/s²), foot forces (4, N)
=========  ==================  =======================================================

Action, by ``action_mode``:

- ``"speed"`` (default, ``semloco/A1Terrain-v0``): ``Box([0, −1], [2, 1])`` — forward speed
  (m/s) and yaw rate (rad/s); the gait (SF, SH, BH) comes from the paper's `GaitSelector`.
  One step = one skill period (`EnvTiming.skill_dt_s`, 133 control ticks ≈ 1/3 s).
- ``"skill"``: ``Box([0, −1, 0.5, 0.02, 0.18], [2, 1, 6, 0.25, 0.34])`` — speed, yaw rate,
  SF (Hz), SH (m), BH (m); same timing.
- ``"motor"`` (``semloco/A1TerrainMotor-v0``): ``Dict`` of five (12,) boxes ``q_des``,
  ``dq_des``, ``kp``, ``kd``, ``tau_ff`` — a raw `MotorCommand` for one 2.5 ms tick. The image
  is re-rendered once per skill period and repeated in between.

Reward = ``progress`` (metres gained along the trail this step) − ``failure_penalty`` on a
failure; both terms are in ``info["reward_terms"]``. ``terminated`` on a failure: a fall
(trunk/hip/thigh touching the ground, trunk tipped over 60°, trunk lower than 12 cm), being
stuck, i.e. trapped (less than ``stuck_progress_m`` gained in ``stuck_window_s`` while asked to
move at 0.3 m/s or more; by default 1.5 m in 6 s: held below 0.25 m/s), or leaving the trail
sideways. ``truncated`` at the trail's end or after ``max_episode_s``.

``info``, and which keys a real robot has (`A1RobotEnv` gives the same keys). *Privileged*
keys are the simulator's ground truth: the benchmarks judge a run by them, a policy that is to
run on the robot must not read them (`semloco.policies` says which policies do).

=========================  ==========================================  ====================
key                        here (simulator)                            on the robot
=========================  ==========================================  ====================
``x_m``, ``y_m``           privileged: true trunk position (m)         odometry
``distance_m``             privileged: true ``x_m`` gained since       odometry
                           ``reset``
``speed_mps``              privileged: true mean forward speed over    odometry
                           the step
``odom_x_m``, ``odom_y_m``  the controller's estimated velocity         the same, from
                           integrated each tick (leg kinematics +      (0, 0)
                           IMU), from where ``reset`` placed the
                           robot (``start_x_m`` or ``options["x_m"]``,
                           y = 0); not updated in ``"motor"`` mode
``odom_heading_rad``       the IMU's yaw relative to its yaw at         the same
                           ``reset``
``time_s``                 episode time                                the same
``terrain``,               privileged: class under the trunk and       None
``terrain_ahead``          ``LOOK_AHEAD_M`` ahead (where the speed
                           policy looks)
``max_safe_speed_mps``,    privileged: those classes' safe speeds      None
``max_safe_speed_ahead_…``
``failure``                privileged judge: None or a                 from the estimate
                           `semloco.sim.failures.Failure` as a dict    (height) or the link
                           (``kind``, ``reason``, ``x_m``, ``t_s``;
                           ``terrain`` under the robot)
``energy_j``               true motor work Σ|τ·q̇|·dt over the step    the motors' own
                                                                       estimate, Σ|τ_est·q̇|·dt
``reward_terms``           from the true progress (``progress``,       from odometry
                           ``failure``)
``labels``                 privileged: with ``segmentation=True``,     absent
                           the RUGD id image matching ``image``
=========================  ==========================================  ====================

After `recover` (``RecoverFromFailures``) the robot stands on the centre line facing along
the trail, and the odometry restarts from the trail, as the operator who put it back knows it:
``odom_y_m`` and ``odom_heading_rad`` from the settled robot's offset and turn from the centre
line (a few cm and up to ~3° on stones), ``odom_x_m`` going on from its estimate. At `reset`
the odometry starts from the settled pose (on the flat start). Like the whole episode, it
repeats exactly for a seed.
"""

from __future__ import annotations

import math
from typing import ClassVar

import gymnasium as gym
import numpy as np

from semloco.control import ControllerConfig, GaitSelector, Skill
from semloco.envs.config import STUCK_MIN_ASKED_MPS, EnvConfig, EnvTiming
from semloco.envs.odometry import Odometry, imu_yaw_rad, quat_yaw_rad
from semloco.envs.spaces import (
    action_space,
    check_action,
    observation_space,
    proprio_of,
    skill_from_action,
)
from semloco.robot import MotorCommand, MujocoRobot, MujocoRobotConfig, RobotState
from semloco.robot.a1 import FRONT_CAMERA
from semloco.sensors import MujocoCamera
from semloco.sim.failures import Failure, SlipWatch, fall_reason
from semloco.sim.pairing import matched_controller
from semloco.terrain import TrailSpec, load_catalogue, load_trail
from semloco.terrain.drag import LayerDrag
from semloco.terrain.world import TerrainWorld

LOOK_AHEAD_M = 1.0


def _yaw_of(state: RobotState) -> float:
    return imu_yaw_rad(proprio_of(state))


class A1TerrainEnv(gym.Env):
    """The A1 walking a trail of semantic terrain (see the module docstring for the spaces).

    Parameters
    ----------
    config : every setting of the env (`EnvConfig`; default: its defaults).
    render_mode : ``"rgb_array"`` (chase camera) or ``"human"`` (MuJoCo viewer; needs a display).
    **options : any `EnvConfig` field by name (``trail=``, ``terrain_seed=``, ...), set on top of
        ``config``; a keyword that is no field raises `TypeError` naming it.
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "render_fps": 3}

    def __init__(self, *, config: EnvConfig | None = None, render_mode: str | None = None, **options):
        cfg = EnvConfig.from_options(config, options, also_accepted=("config", "render_mode"))
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.config = cfg
        action_mode, model_path = cfg.action_mode, cfg.model_path
        self.catalogue = load_catalogue(cfg.catalogue_path)
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.timing = cfg.timing or EnvTiming()
        self.failure_penalty = float(cfg.failure_penalty)
        self.stuck_window_s, self.stuck_progress_m = cfg.stuck_window_s, cfg.stuck_progress_m
        self.world = self._make_world(cfg)
        limit_s = cfg.max_episode_s
        self.max_episode_s = limit_s if limit_s is not None else self._default_max_episode_s()
        rc = cfg.robot_config or MujocoRobotConfig(control_dt_s=self.timing.control_dt_s, profile=cfg.profile)
        if rc.control_dt_s != self.timing.control_dt_s:
            raise ValueError(
                f"robot control_dt_s={rc.control_dt_s} differs from the env's {self.timing.control_dt_s}"
            )
        self.robot = MujocoRobot(self.world.model, rc)
        self.robot.track_energy = True  # info["energy_j"]
        if self.world.foot_ground is not None:  # the feet's plates first: the drag reads the feet after
            self.robot.before_substep.append(self.world.foot_ground)
        self.drag = LayerDrag(self.world, self.world.model, refresh_every=rc.substeps)
        self.robot.before_substep.append(self.drag)
        cc = cfg.controller_config or ControllerConfig(control_dt_s=self.timing.control_dt_s)
        self.controller = matched_controller(self.robot, cc, model_path=model_path)
        self.selector = GaitSelector()
        width, height = cfg.image_size
        # built now when it will render, so that a missing GL back end fails here
        self._camera = self._front_camera() if cfg.camera else None
        self._chase: MujocoCamera | None = None
        self._viewer = None

        self.observation_space = observation_space(width, height)
        self.action_space = action_space(action_mode)
        self._image = np.zeros((height, width, 3), np.uint8)
        self._camera_on = bool(cfg.camera)
        self._segmentation = bool(cfg.segmentation)
        self._labels = np.zeros((height, width), np.uint8)
        self._ticks_since_render = 0
        self._start_x = 0.0  # where `reset` placed the robot
        self._step_energy_j = 0.0
        self.odometry = Odometry()
        self._slips = SlipWatch()  # tells a slip from a bump in each fall's record
        self._proprio = np.zeros(38, np.float32)

    def _make_world(self, cfg: EnvConfig) -> TerrainWorld:
        """The streamed world of the env's layout (here: ``cfg.trail``, loaded as `trail`)."""
        trail = cfg.trail
        self.trail = trail if isinstance(trail, TrailSpec) else load_trail(trail, self.catalogue)
        self.trail.validate(self.catalogue)
        # without the camera nothing renders: the textures and the GL context wait for first use
        return TerrainWorld(
            self.trail,
            self.catalogue,
            seed=cfg.terrain_seed,
            config=cfg.world_config,
            model_path=cfg.model_path,
            textures=bool(cfg.camera),
        )

    def _default_max_episode_s(self) -> float:
        """The time limit when ``max_episode_s`` is None: the trail at 0.25 m/s, plus 30 s."""
        return self.trail.length_m / 0.25 + 30.0

    def _stream_world(self) -> None:
        """Keep the world's window of tiles around the robot."""
        self.world.update(float(self.robot.data.qpos[0]))

    @property
    def camera(self) -> MujocoCamera:
        """The front camera; with ``camera=False`` it is built on first use (and so never
        when only the physics runs), its frames still rendered only on request."""
        if self._camera is None:
            self._camera = self._front_camera()
        return self._camera

    def _front_camera(self) -> MujocoCamera:
        width, height = self.config.image_size
        self.world.paint_textures()
        return MujocoCamera(
            self.world.model,
            self.robot.data,
            FRONT_CAMERA,
            width,
            height,
            geom_labels=self.world.geom_labels,
            background_label=self.world.background_label(),
            hfield_versions=self.world.hfield_versions,
            samples=self.config.camera_samples,
            cull_geoms=self.world.tile_geoms,
        )

    # --- gym API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Stand the robot at the start (``options["x_m"]`` to start elsewhere) and settle."""
        super().reset(seed=seed)
        self.robot.rng = np.random.default_rng(self.np_random.integers(2**63))
        x = float((options or {}).get("x_m", self.world.config.start_x_m))
        if not 0.0 <= x < self.trail.length_m - 1.0:
            raise ValueError(f"start x_m={x} outside the trail (0 … {self.trail.length_m - 1.0:.1f} m)")
        placed = self._place_robot(x, yaw=0.0)
        self.odometry.reset(x, 0.0, _yaw_of(placed))
        self._start_x = x
        self._time_s = 0.0
        self._step_energy_j = 0.0
        self._progress_log = [(0.0, x)]
        self._last_x = x
        self._failure = None
        obs = self._observation(render=True)
        return obs, self._info(speed=0.0, terms={"progress": 0.0, "failure": 0.0})

    def step(self, action):
        check_action(self.action_space, self.action_mode, action)
        if self._failure is not None:
            raise RuntimeError("step() after a failure: call reset() (or use RecoverFromFailures)")
        if self.action_mode == "motor":
            cmd = MotorCommand(
                **{k: np.asarray(action[k], float) for k in ("q_des", "dq_des", "kp", "kd", "tau_ff")}
            )
            self._run_ticks(1, command=cmd)
            self._ticks_since_render += 1
            render = self._ticks_since_render >= self.timing.ticks_per_skill
        else:
            self._run_ticks(
                self.timing.ticks_per_skill, skill=skill_from_action(self.action_mode, action, self.selector)
            )
            render = True
        x = float(self.robot.data.qpos[0])
        progress = x - self._last_x
        dt = self.timing.control_dt_s * (1 if self.action_mode == "motor" else self.timing.ticks_per_skill)
        speed = progress / dt
        self._last_x = x
        failure = self._failure or self._check_failure(action)
        self._failure = failure
        # rounded to 1 nm, so that a replay on another machine (other BLAS kernels, other last
        # bits) still reports the same reward; on one machine runs repeat bit for bit
        # (`semloco.control.qp_backend`)
        terms = {"progress": round(progress, 9), "failure": -self.failure_penalty if failure else 0.0}
        terminated = failure is not None
        truncated = (not terminated) and (
            x >= self.trail.length_m - 1.0 or self._time_s >= self.max_episode_s
        )
        obs = self._observation(render=render)
        return obs, float(sum(terms.values())), terminated, truncated, self._info(speed=speed, terms=terms)

    def render(self):
        if self.render_mode == "rgb_array":
            if self._chase is None:
                self.world.paint_textures()
                self._chase = MujocoCamera(
                    self.world.model,
                    self.robot.data,
                    "chase",
                    640,
                    480,
                    hfield_versions=self.world.hfield_versions,
                    cull_geoms=self.world.tile_geoms,
                )
            return self._chase.read().rgb
        if self.render_mode == "human":
            return self._render_human()
        return None

    def close(self):
        for cam in (self._camera, self._chase):
            if cam is not None:
                cam.close()
        self._camera = self._chase = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    # --- recovery (used by RecoverFromFailures) ------------------------------------------------
    def recover(self) -> tuple[dict, dict]:
        """Put the robot back on its feet where it failed, facing along the trail.

        Returns
        -------
        observation : the observation of the robot standing again (the failure step's one
            shows it fallen).
        odometry : the ``odom_*`` info keys restarted by the put-back.
        """
        x = min(max(float(self.robot.data.qpos[0]), 0.5), self.trail.length_m - 1.5)
        placed = self._place_robot(x, yaw=0.0)
        self._failure = None
        self._last_x = x
        self._progress_log = [(self._time_s, x)]
        # The operator who put it back tells it where the trail is: the lateral odometry and
        # the heading restart from the trail's centre line and direction, the distance walked
        # goes on. Settling on stones turns the robot by up to ~3°; counting heading 0 from
        # the settled pose instead walked it off the trail at 2-6 cm per metre.
        settled = self.robot.privileged_state()
        trail_yaw_on_imu = _yaw_of(placed) - quat_yaw_rad(settled.base_quat_wxyz)
        self.odometry.reset(float(self.odometry.xy_m[0]), float(settled.base_pos_m[1]), trail_yaw_on_imu)
        obs = self._observation(render=True)
        return obs, self.odometry.info(self._proprio)

    # --- internals --------------------------------------------------------------------------------
    def _place_robot(self, x: float, yaw: float) -> RobotState:
        """Stand the robot at ``x`` facing ``yaw`` and settle; the last state read (the IMU
        heading the odometry counts from)."""
        self.world.reset(x)
        z = float(self.world.ground_height(np.array([x - 0.2, x, x + 0.2]), np.zeros(3)).max())
        return self._stand_at((x, 0.0, z + 0.29), yaw)

    def _stand_at(self, base_pos_m: tuple[float, float, float], yaw: float) -> RobotState:
        """Put the robot's trunk at ``base_pos_m`` facing ``yaw`` and let it settle standing;
        the last state read."""
        quat = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        state = self.robot.reset(base_pos_m=base_pos_m, base_quat_wxyz=quat)
        self.drag.reset()
        self._slips.reset()
        self.controller.reset(state, standing=True)
        for _ in range(round(self.timing.settle_s / self.timing.control_dt_s)):
            state = self.robot.read_state()
            self.robot.apply(self.controller.step(state, None))
        self._ticks_since_render = self.timing.ticks_per_skill
        return state

    def _run_ticks(self, ticks: int, skill: Skill | None = None, command: MotorCommand | None = None) -> None:
        robot, ctrl = self.robot, self.controller
        energy0 = robot.energy_j
        odom, dt_s = self.odometry, self.timing.control_dt_s
        for k in range(ticks):
            if command is None:
                cmd = ctrl.step(robot.read_state(), skill)
                # raw motor commands run no estimator: no odometry then (as on the robot)
                odom.advance(ctrl.diagnostics.velocity_world_mps, dt_s)
            else:
                cmd = command
            robot.apply(cmd)
            if k % 20 == 19 or k == ticks - 1:
                self._stream_world()
                truth = robot.privileged_state()
                t_s = self._time_s + (k + 1) * self.timing.control_dt_s
                self._slips.sample(truth, t_s)
                reason = fall_reason(truth)
                if reason is not None:
                    x_m = float(robot.data.qpos[0])
                    self._failure = self._failure_record("fall", reason, x_m, t_s, self._slips.cause(t_s))
                    break
        self._time_s += ticks * self.timing.control_dt_s
        self._step_energy_j = robot.energy_j - energy0

    def _check_failure(self, action) -> dict | None:
        x, y = float(self.robot.data.qpos[0]), float(self.robot.data.qpos[1])
        if abs(y) > self.world.config.width_m / 2 - 0.25:
            return self._failure_record(
                "off_trail", f"left the trail sideways (y = {y:.2f} m)", x, self._time_s
            )
        self._progress_log.append((self._time_s, x))
        asked = self.action_mode == "motor" or float(np.asarray(action, float)[0]) >= STUCK_MIN_ASKED_MPS
        while self._progress_log and self._progress_log[0][0] < self._time_s - self.stuck_window_s:
            t0, x0 = self._progress_log.pop(0)
            if asked and self._time_s - t0 >= self.stuck_window_s and x - x0 < self.stuck_progress_m:
                reason = f"gained {x - x0:.2f} m in {self.stuck_window_s:.0f} s"
                return self._failure_record("stuck", reason, x, self._time_s)
        return None

    def _failure_record(
        self, kind: str, reason: str, x_m: float, t_s: float, cause: str | None = None
    ) -> dict:
        # place and time to 1 µm / 1 µs (no one needs the last bits of a fall's place)
        terrain = self.world.terrain_at(x_m).name
        failure = Failure(kind, reason, x_m=round(x_m, 6), t_s=round(t_s, 6), terrain=terrain, cause=cause)
        return failure.to_json()

    def _observation(self, render: bool) -> dict:
        if render and self._camera_on:
            frame = self.camera.read(labels=self._segmentation)
            self._image = frame.rgb
            if self._segmentation:
                self._labels = frame.labels.astype(np.uint8)
            self._ticks_since_render = 0
        self._proprio = proprio_of(self.robot.read_state())
        return {"image": self._image.copy(), "proprio": self._proprio.copy()}

    def _info(self, speed: float, terms: dict) -> dict:
        # positions rounded to 1 nm, like the reward: replayed episodes report identical info
        x, y = round(float(self.robot.data.qpos[0]), 9), round(float(self.robot.data.qpos[1]), 9)
        here, ahead = self.world.terrain_at(x), self.world.terrain_at(x + LOOK_AHEAD_M)
        return {
            "x_m": x,
            "y_m": y,
            "distance_m": round(x - self._start_x, 9),
            "speed_mps": round(speed, 9),
            "time_s": self._time_s,
            "terrain": here.name,
            "terrain_ahead": ahead.name,
            "max_safe_speed_mps": here.max_safe_speed_mps,
            "max_safe_speed_ahead_mps": ahead.max_safe_speed_mps,
            "failure": self._failure,
            "energy_j": round(self._step_energy_j, 6),
            "reward_terms": dict(terms),
            **self.odometry.info(self._proprio),
            **({"labels": self._labels.copy()} if self._segmentation else {}),
        }

    def _render_human(self):
        import os

        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RuntimeError(
                "render_mode='human' needs a display (DISPLAY is not set); "
                "use render_mode='rgb_array' for headless rendering"
            )
        if self._viewer is None:
            import mujoco.viewer

            self.world.paint_textures()
            self._viewer = mujoco.viewer.launch_passive(self.world.model, self.robot.data)
        self._viewer.sync()
        return None
