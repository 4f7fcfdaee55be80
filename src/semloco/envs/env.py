"""`SemlocoEnv`: the one Gymnasium env, a task on a backend, in the spirit of dm_control.

An env is composed, not subclassed:

- a **task** (`semloco.envs.tasks`: `TrailTask` or `FieldTask`) says where an episode starts,
  what progress and the end are, when the robot left the course, where it is put back and
  what it is told then, and its own observations and info keys;
- a **backend** (`semloco.envs.backends`: `MujocoBackend`, the simulated A1 on a
  `semloco.terrain.world.TiledWorld`, or `UdpBackend`, a robot with no simulator behind it)
  runs the ticks, sees falls, and says where the robot is (truth or odometry);
- the **controller** (`semloco.control.LocomotionController`) turns the skill of each step into
  motor commands, on the clock of `EnvTiming`;
- one **failure judge**: a fall (the backend's), leaving the course (the task's) or being stuck
  (`semloco.envs.judge.StuckRule`), the latter two judged only where positions are the
  simulator's truth, and one put-back rule: up to ``max_failures`` failures are put back by
  the env itself (`FailureLog`); `semloco.envs.wrappers.RecoverFromFailures` puts them back
  after the step instead.

The registered ids build it through `semloco.envs.factory`; their docstrings give the spaces.

Observation (``Dict``)

=========  ===============================  =================================================
key        space                            content
=========  ===============================  =================================================
image      Box(0, 255, (H, W, 3), uint8)    front camera RGB (424×240 by default)
proprio    Box(−inf, inf, (38,), float32)   what the A1 measures: q (12, rad), q̇ (12, rad/s),
                                            IMU quaternion w,x,y,z (4), gyro (3, rad/s),
                                            accelerometer (3, m/s²), foot forces (4, N)
goal       Box(−inf, inf, (2,), float32)    field task only: the goal in the body frame from
                                            odometry (metres ahead, to the left)
=========  ===============================  =================================================

Action, by ``action_mode`` (`semloco.envs.spaces`):

- ``"speed"`` (default): ``Box([0, −1], [2, 1])`` — forward speed (m/s) and yaw rate (rad/s);
  the gait (SF, SH, BH) comes from the paper's `GaitSelector`. One step = one skill period
  (`EnvTiming.skill_dt_s`, 133 control ticks ≈ 1/3 s).
- ``"skill"``: ``Box([0, −1, 0.5, 0.02, 0.18], [2, 1, 6, 0.25, 0.34])`` — speed, yaw rate,
  SF (Hz), SH (m), BH (m); same timing.
- ``"motor"`` (trail task): ``Dict`` of five (12,) boxes ``q_des``, ``dq_des``, ``kp``, ``kd``,
  ``tau_ff`` — a raw `MotorCommand` for one 2.5 ms tick. The image is re-rendered once per
  skill period and repeated in between.

Reward = ``progress`` (the task's: metres gained along a trail, metres the distance to a
field's goal shrank) − ``failure_penalty`` on a failure; both terms are in
``info["reward_terms"]``.

``info``; *privileged* keys are the simulator's ground truth (a policy meant for the robot
reads none of them; `semloco.policies` says which policies do), on a robot they come from
the odometry or are None:

=========================  ==========================================  ====================
key                        simulator                                   robot
=========================  ==========================================  ====================
``x_m``, ``y_m``           privileged: true trunk position (m)         odometry
``speed_mps``              privileged: true distance walked over the   odometry
                           step / its duration (along +x on a trail)
``odom_x_m``,              the controller's estimated velocity         the same
``odom_y_m``               integrated each tick, from the pose the
                           robot was told at reset or put-back; not
                           updated in ``"motor"`` mode
``odom_heading_rad``       the IMU's yaw relative to that pose's        the same
``time_s``                 episode time                                the same
``terrain``,               privileged: class under the trunk and       None
``terrain_ahead``          `LOOK_AHEAD_M` ahead (where the speed
                           policy looks)
``max_safe_speed_mps``,    privileged: those classes' safe speeds      None
``max_safe_speed_ahead_…``
``failure``                privileged judge: None or a                 from the estimate
                           `semloco.sim.failures.Failure` as a dict    (height) or the link
``failures``,              failures this episode and their records     the same
``failure_log``
``energy_j``               true motor work Σ|τ·q̇|·dt over the step    the motors' own
                                                                       estimate Σ|τ_est·q̇|·dt
``reward_terms``           ``progress``, ``failure``                   from odometry
``labels``                 privileged: with ``segmentation=True``,     absent
                           the RUGD id image matching ``image``
``distance_m``             trail: ``x_m`` gained since ``reset``       odometry
``heading_rad``,           field: true heading, distance to the goal,  odometry
``distance_to_goal_m``,    whether it is reached, the true path
``goal_reached``,          walked so far
``path_length_m``
``odometry``, ``link``     absent                                      ``"estimated"``, the
                                                                       link's statistics
=========================  ==========================================  ====================

Like the whole episode, the odometry repeats exactly for a seed: ``terrain_seed`` fixes the
world, the ``seed`` of ``reset`` the robot's measurement noise.
"""

from __future__ import annotations

import numpy as np
from gymnasium import Env, spaces

from semloco.control import GaitSelector, LocomotionController
from semloco.envs.backends import Backend, TickFailure
from semloco.envs.config import EnvConfig, EnvTiming
from semloco.envs.judge import FailureLog, Pose, StuckRule
from semloco.envs.odometry import Odometry, imu_yaw_rad
from semloco.envs.spaces import PROPRIO_DIM, action_space, check_action, observation_space, proprio_of
from semloco.envs.spaces import skill_from_action as _skill
from semloco.envs.tasks import LOOK_AHEAD_M, Task
from semloco.robot import MotorCommand
from semloco.sim.failures import Failure

__all__ = ["LOOK_AHEAD_M", "PRIVILEGED_INFO_KEYS", "SemlocoEnv"]

_MOTOR_KEYS = ("q_des", "dq_des", "kp", "kd", "tau_ff")

PRIVILEGED_INFO_KEYS = (
    "x_m", "y_m", "speed_mps", "terrain", "terrain_ahead", "max_safe_speed_mps", "max_safe_speed_ahead_mps",
    "failure", "failures", "failure_log", "energy_j", "reward_terms", "labels",
)  # fmt: skip
"""``info`` keys of every task that a real robot would not have (the simulator's truth and the
judge's verdicts); a policy meant for the robot reads none of them (``odom_*`` and ``time_s``
it may). `SemlocoEnv.privileged_info_keys` adds the task's own."""


class SemlocoEnv(Env):
    """A task on a backend, driven by the locomotion controller (see the module docstring).

    Parameters
    ----------
    task : what the episode asks (`TrailTask`, `FieldTask`).
    backend : the robot and what can be known about it (`MujocoBackend`, `UdpBackend`).
    controller : the locomotion controller, on ``timing``'s control period.
    config : the env's settings (action mode, image size, penalty, time limit, stuck rule,
        camera, segmentation).
    timing : the env's clocks.
    max_failures : failures the env puts back itself before one ends the episode (0: the
        first failure terminates it).
    render_mode : one of the backend's ``render_modes`` or None.
    """

    def __init__(
        self,
        task: Task,
        backend: Backend,
        controller: LocomotionController,
        *,
        config: EnvConfig,
        timing: EnvTiming,
        max_failures: int = 0,
        render_mode: str | None = None,
    ):
        self.metadata = {"render_modes": list(backend.render_modes), "render_fps": 3}
        if render_mode not in (None, *backend.render_modes):
            raise ValueError(
                f"render_mode must be one of {backend.render_modes} or None, got {render_mode!r}"
            )
        if controller.config.control_dt_s != timing.control_dt_s:
            raise ValueError(
                f"controller control_dt_s={controller.config.control_dt_s} differs from the env's "
                f"{timing.control_dt_s} (EnvTiming.control_dt_s)"
            )
        self.task, self.backend, self.controller = task, backend, controller
        self.robot, self.world = backend.robot, backend.world
        self.config, self.timing, self.render_mode = config, timing, render_mode
        self.action_mode = config.action_mode
        self.failure_penalty = float(config.failure_penalty)
        limit_s = config.max_episode_s
        self.max_episode_s = limit_s if limit_s is not None else task.default_max_episode_s()
        self.selector = GaitSelector()
        self.odometry = Odometry()
        self.stuck = StuckRule(
            config.stuck_window_s, config.stuck_progress_m, task.made_good, task.stuck_verb
        )
        self.failure_log = FailureLog(max_failures)
        width, height = config.image_size
        self.observation_space = spaces.Dict(
            {**observation_space(width, height).spaces, **task.observation_spaces()}
        )
        self.action_space = action_space(self.action_mode)
        self._image = np.zeros((height, width, 3), np.uint8)
        self._labels = np.zeros((height, width), np.uint8)
        self._proprio = np.zeros(PROPRIO_DIM, np.float32)
        # the renderer is made on the first frame, in the process that renders: a GL context
        # made here would be inherited by the workers a vector env forks, and hang them
        self._camera_on, self._segmentation = bool(config.camera), bool(config.segmentation)
        self._ticks_since_render = 0
        self._start = Pose(0.0, 0.0)
        self._last_xy = (0.0, 0.0)
        self._walked_m = self._time_s = self._step_energy_j = 0.0
        self._failure: dict | None = None

    @property
    def privileged_info_keys(self) -> tuple[str, ...]:
        """The ``info`` keys of this env a policy meant for the robot must not read."""
        return (*PRIVILEGED_INFO_KEYS, *self.task.privileged_info_keys)

    @property
    def max_failures(self) -> int:
        """Failures the env puts back itself before one ends the episode."""
        return self.failure_log.max_failures

    @max_failures.setter
    def max_failures(self, value: int) -> None:
        self.failure_log.max_failures = FailureLog(value).max_failures  # checked there

    @property
    def camera(self):
        """The front camera (simulator: built on first use, its frames rendered on request)."""
        return self.backend.camera

    # --- gym API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Stand the robot at the task's start (``options``: ``x_m``, and on a field ``y_m``,
        ``heading_rad``, to start elsewhere) and settle; the odometry starts from that pose."""
        super().reset(seed=seed)
        self.backend.reseed(self.np_random)
        pose = self.task.start_pose(options or {})
        placed = self.backend.place(pose, self.controller, self.timing)
        self._ticks_since_render = self.timing.ticks_per_skill
        self._start, self._last_xy = pose, (pose.x_m, pose.y_m)
        self._walked_m = self._time_s = self._step_energy_j = 0.0
        self._failure = None
        self.failure_log.reset()
        self.stuck.restart(0.0, self._last_xy)
        self._measure(render=True)
        # heading 0 is the pose's: the IMU yaw of the placed robot (a robot: of its first measurement)
        yaw0 = imu_yaw_rad(self._proprio if placed is None else proprio_of(placed))
        self.odometry.reset(pose.x_m, pose.y_m, yaw0 - pose.heading_rad)
        return self._observation(), self._info(0.0, {"progress": 0.0, "failure": 0.0}, None)

    def step(self, action):
        check_action(self.action_space, self.action_mode, action)
        if self._failure is not None:
            raise RuntimeError(
                "step() after the failure that ended the episode: call reset() "
                "(on a trail, RecoverFromFailures puts the robot back instead)"
            )
        start_xy = self.backend.position_xy(self.odometry)
        tick_failure, ticks, render = self._run(action)
        xy = self.backend.position_xy(self.odometry)
        progress, walked = self.task.step_terms(start_xy, self._last_xy, xy)
        self._walked_m += walked
        self._last_xy = xy
        speed = walked / (ticks * self.timing.control_dt_s)
        failure = self._judge(tick_failure, xy, action)
        # rounded to 1 nm, so that a replay on another machine (other BLAS kernels, other last
        # bits) still reports the same reward; on one machine runs repeat bit for bit
        terms = {"progress": round(progress, 9), "failure": -self.failure_penalty if failure else 0.0}
        terminated = failure is None and self.task.reached(xy)
        put_back = False
        if failure is not None:
            self._failure = failure
            put_back = self.failure_log.record(failure)
            if put_back:
                self.recover()
            else:
                terminated = True
        truncated = not terminated and (self.task.at_end(xy) or self._time_s >= self.max_episode_s)
        if failure is not None and not put_back and not self.backend.observes_after_failure:
            obs = self._observation(blank=True)
        else:
            self._measure(render=render or put_back)
            obs = self._observation()
        return obs, float(sum(terms.values())), terminated, truncated, self._info(speed, terms, failure)

    def render(self):
        return self.backend.render(self.render_mode, self._image)

    def close(self):
        self.backend.close()

    # --- recovery ----------------------------------------------------------------------------
    def recover(self) -> tuple[dict, dict]:
        """Put the robot back on its feet where it failed, as the task's operator does, and tell
        it what the task says (its odometry restarts from that).

        Returns
        -------
        observation : the observation of the robot standing again (the failure step's shows
            it fallen).
        odometry : the ``odom_*`` info keys restarted by the put-back.

        Raises
        ------
        RuntimeError
            On a robot: only its operator can put it back (then ``reset``).
        """
        if not self.backend.privileged:
            raise RuntimeError("a robot is put back by its operator: stand it up and call reset()")
        pose = self.task.put_back_pose(self.backend.position_xy(self.odometry))
        placed = self.backend.place(pose, self.controller, self.timing)
        self._ticks_since_render = self.timing.ticks_per_skill
        x0, y0, yaw0 = self.task.odometry_after_put_back(
            pose, imu_yaw_rad(proprio_of(placed)), self.backend.truth(), self.odometry.xy_m
        )
        self.odometry.reset(x0, y0, yaw0)
        self._failure = None
        self._last_xy = (pose.x_m, pose.y_m)
        self.stuck.restart(self._time_s, self._last_xy)
        self._measure(render=True)
        return self._observation(), self.odometry.info(self._proprio)

    # --- internals --------------------------------------------------------------------------------
    def _run(self, action) -> tuple[TickFailure | None, int, bool]:
        """One action's ticks; the failure they saw, how many ticks and whether to render."""
        skill = command = None
        if self.action_mode == "motor":
            command = MotorCommand(**{k: np.asarray(action[k], float) for k in _MOTOR_KEYS})
            ticks = 1
            self._ticks_since_render += 1
            render = self._ticks_since_render >= self.timing.ticks_per_skill
        else:
            skill = _skill(self.action_mode, action, self.selector)
            ticks, render = self.timing.ticks_per_skill, True
        failure, energy_j = self.backend.run(
            ticks, self.controller, self.odometry, self.timing, self._time_s, skill, command
        )
        self._time_s += ticks * self.timing.control_dt_s
        self._step_energy_j = energy_j
        return failure, ticks, render

    def _judge(self, tick_failure: TickFailure | None, xy, action) -> dict | None:
        """The step's failure: a fall (or a lost link) from the ticks; else, where positions
        are the truth, leaving the course or being stuck."""
        if tick_failure is not None:
            return self._record(
                tick_failure.kind, tick_failure.reason, xy, tick_failure.t_s, tick_failure.cause
            )
        if not self.backend.privileged:
            return None
        reason = self.task.off_course(xy)
        if reason is not None:
            return self._record(self.task.off_course_kind, reason, xy, self._time_s)
        asked = None if self.action_mode == "motor" else float(np.asarray(action, float)[0])
        reason = self.stuck.check(self._time_s, xy, asked)
        return None if reason is None else self._record("stuck", reason, xy, self._time_s)

    def _record(self, kind: str, reason: str, xy, t_s: float, cause: str | None = None) -> dict:
        # place and time to 1 µm / 1 µs (no one needs the last bits of a failure's place)
        x, y = xy
        terrain = self.backend.terrain_at(x, y)
        where = {"y_m": round(y, 6)} if self.task.records_y else {}
        return Failure(
            kind, reason, x_m=round(x, 6), t_s=round(t_s, 6), terrain=terrain and terrain.name, cause=cause,
            **where,
        ).to_json()  # fmt: skip

    def _measure(self, render: bool) -> None:
        """Read the robot (and, when ``render``, the camera) into the observation's buffers."""
        if render and self._camera_on:
            frame = self.backend.frame(labels=self._segmentation)
            if frame is not None:
                self._image = frame.rgb
                if self._segmentation:
                    self._labels = frame.labels.astype(np.uint8)
            self._ticks_since_render = 0
        self._proprio = proprio_of(self.robot.read_state())

    def _observation(self, blank: bool = False) -> dict:
        """The observation from the buffers (``blank``: zero proprioception, after a robot's
        failure, when the link may be gone)."""
        proprio = np.zeros(PROPRIO_DIM, np.float32) if blank else self._proprio.copy()
        extra = self.task.observe(self.odometry.info(self._proprio))
        return {"image": self._image.copy(), "proprio": proprio, **extra}

    def _info(self, speed: float, terms: dict, failure: dict | None) -> dict:
        x, y = xy = self.backend.position_xy(self.odometry)
        heading = self.backend.heading_rad(self.odometry, self._proprio)
        # positions rounded to 1 nm, like the reward: replayed episodes report identical info
        rx, ry = round(x, 9), round(y, 9)
        here, ahead = self.task.look_points((rx, ry), heading)
        here, ahead = self.backend.terrain_at(*here), self.backend.terrain_at(*ahead)
        return {
            "x_m": rx,
            "y_m": ry,
            "speed_mps": round(speed, 9),
            "time_s": self._time_s,
            "terrain": here and here.name,
            "terrain_ahead": ahead and ahead.name,
            "max_safe_speed_mps": here and here.max_safe_speed_mps,
            "max_safe_speed_ahead_mps": ahead and ahead.max_safe_speed_mps,
            "failure": failure,
            **self.failure_log.info(),
            "energy_j": round(self._step_energy_j, 6),
            "reward_terms": dict(terms),
            **self.odometry.info(self._proprio),
            **self.task.info(xy, heading, self._start, self._walked_m, failure is not None),
            **self.backend.extra_info(),
            **({"labels": self._labels.copy()} if self._segmentation else {}),
        }
