"""Backends: the robot an env drives, and what can be known about it.

`MujocoBackend` is the simulated A1 on a `semloco.terrain.world.TiledWorld`: positions and
falls are the simulator's truth (`semloco.sim.failures.fall_reason`, checked every
`EnvTiming.fall_check_ticks`), the world streams its tiles around the robot, and the front
camera renders the terrain. `UdpBackend` is any `semloco.robot.Robot` with no simulator
behind it (the real A1 over UDP, or its emulator): positions are the robot's odometry, a fall
is the estimated trunk height below `ESTIMATED_FALL_HEIGHT_M` or a lost link, and images come
from its `semloco.sensors.Camera`. Both run the same controller on the same clock, tick by
tick, and report the motor work of a step.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from typing import ClassVar

import mujoco
import numpy as np

from semloco.control import LocomotionController, Skill, stand_up_on
from semloco.envs.config import EnvTiming
from semloco.envs.judge import Pose
from semloco.envs.odometry import Odometry
from semloco.robot import MotorCommand, MujocoRobot, RobotState
from semloco.robot.a1 import FRONT_CAMERA, PLACE_HEIGHT_M, STAND_HEIGHT_M
from semloco.robot.geometry import quat_yaw_rad
from semloco.robot.udp.client import RobotLinkError
from semloco.sensors import MujocoCamera
from semloco.sensors.camera import CameraFrame
from semloco.sensors.imaging import CameraImaging, ImagingConfig
from semloco.sim.failures import SlipWatch, fall_reason
from semloco.sim.recorder import TickRecorder
from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.drag import LayerDrag
from semloco.terrain.world import TiledWorld

ESTIMATED_FALL_HEIGHT_M = 0.15
"""On a robot, a trunk the controller estimates lower than this has fallen."""


@dataclass(frozen=True)
class TickFailure:
    """A failure seen while the ticks ran: its kind, reason, time and (a fall's) cause."""

    kind: str
    reason: str
    t_s: float
    cause: str | None = None


class MujocoBackend:
    """The simulated A1 on a tiled world (see the module docstring).

    Parameters
    ----------
    world : the terrain world.
    robot, drag : the robot on ``world``'s model and its layer drag
        (`semloco.sim.world_robot.robot_on_world`).
    image_size : (width, height) of the front camera.
    camera_samples : its multisampling.
    imaging : what the camera does to its frames (`semloco.sensors.imaging`: exposure, white
        balance, motion blur, noise, compression); None: the rendered frames as they are.
    """

    privileged: ClassVar[bool] = True
    """Positions are the simulator's truth: the judge may read them."""
    observes_after_failure: ClassVar[bool] = True
    """After an episode-ending failure the simulator still renders and measures."""
    render_modes: ClassVar[tuple[str, ...]] = ("rgb_array", "human")
    """``rgb_array``: the chase camera; ``human``: MuJoCo's viewer (needs a display)."""

    def __init__(
        self,
        world: TiledWorld,
        robot: MujocoRobot,
        drag: LayerDrag,
        image_size: tuple[int, int],
        camera_samples: int = 0,
        imaging: ImagingConfig | None = None,
    ):
        self.world, self.robot, self.drag = world, robot, drag
        self.imaging = None if imaging is None else CameraImaging(self._with_camera_geometry(imaging))
        self.robot.track_energy = True  # info["energy_j"]
        self.image_size, self.camera_samples = image_size, camera_samples
        self._slips = SlipWatch()  # tells a slip from a bump in each fall's record
        self.recorder: TickRecorder | None = TickRecorder(robot, drag)
        """The last 2 s of ticks, for failure records (`semloco.envs.forensics`); None: off."""
        self._camera: MujocoCamera | None = None
        self._chase: MujocoCamera | None = None
        self._viewer = None

    # --- placing and stepping ----------------------------------------------------------------
    def reseed(self, np_random: np.random.Generator) -> None:
        """The robot's random stream (its sensor noise) from the env's generator."""
        seed = np_random.integers(2**63)
        self.robot.rng = np.random.default_rng(seed)
        if self.imaging is not None:  # a stream of its own: the robot's stays what it was
            self.imaging.reseed(np.random.default_rng([seed, 1]))

    def _with_camera_geometry(self, imaging: ImagingConfig) -> ImagingConfig:
        """``imaging`` with the front camera's field of view and standing height."""
        m = self.world.model
        cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, FRONT_CAMERA)
        height = STAND_HEIGHT_M + float(m.cam_pos[cam][2])
        return replace(imaging, fovy_deg=float(m.cam_fovy[cam]), camera_height_m=height)

    def place(self, pose: Pose, controller: LocomotionController, timing: EnvTiming) -> RobotState:
        """Stand the robot at ``pose`` above the ground and let it settle standing; the last
        state read (its IMU heading is the pose's)."""
        x, y = pose.x_m, pose.y_m
        self.world.reset(x, y)
        z = self.world.stand_height_m(x, y) + PLACE_HEIGHT_M
        yaw = pose.heading_rad
        quat = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        state = self.robot.reset(base_pos_m=(x, y, z), base_quat_wxyz=quat)
        self.drag.reset()
        self._slips.reset()
        if self.recorder is not None:
            self.recorder.reset()
        controller.reset(state, standing=True)
        with controller.one_thread:
            for _ in range(round(timing.settle_s / timing.control_dt_s)):
                state = self.robot.read_state()
                self.robot.apply(controller.step(state, None))
        return state

    def run(
        self,
        ticks: int,
        controller: LocomotionController,
        odometry: Odometry,
        timing: EnvTiming,
        t0_s: float,
        skill: Skill | None = None,
        command: MotorCommand | None = None,
    ) -> tuple[TickFailure | None, float]:
        """Run ``ticks`` control ticks of ``skill`` (or the raw ``command``), checking for a fall
        every `EnvTiming.fall_check_ticks` and at the end; the fall (if any) and the true motor
        work Σ|τ·q̇|·dt (J)."""
        robot = self.robot
        energy0 = robot.energy_j
        with controller.one_thread:  # the ticks' BLAS on one thread, switched once
            failure = self._ticks(ticks, controller, odometry, timing, t0_s, skill, command)
        return failure, robot.energy_j - energy0

    def _ticks(self, ticks, controller, odometry, timing, t0_s, skill, command) -> TickFailure | None:
        robot, dt_s, every, recorder = self.robot, timing.control_dt_s, timing.fall_check_ticks, self.recorder
        for k in range(ticks):
            if command is None:
                state = robot.read_state()
                cmd = controller.step(state, skill)
                # raw motor commands run no estimator: no odometry then (as on the robot)
                odometry.advance(controller.diagnostics.velocity_world_mps, dt_s)
            else:
                cmd, state = command, None
            robot.apply(cmd)
            if recorder is not None:  # forensics: this tick's row (`semloco.sim.forensics`)
                recorder.tick(t0_s + (k + 1) * dt_s, state, controller, skill)
            if k % every == every - 1 or k == ticks - 1:
                self.world.update(float(robot.data.qpos[0]), float(robot.data.qpos[1]))
                truth = robot.privileged_state()
                t_s = t0_s + (k + 1) * dt_s
                self._slips.sample(truth, t_s)
                reason = fall_reason(truth)
                if reason is not None:
                    return TickFailure("fall", reason, t_s, self._slips.cause(t_s))
        return None

    # --- what is known -----------------------------------------------------------------------
    def position_xy(self, odometry: Odometry) -> tuple[float, float]:
        """The true trunk position (m)."""
        return float(self.robot.data.qpos[0]), float(self.robot.data.qpos[1])

    def heading_rad(self, odometry: Odometry, proprio: np.ndarray) -> float:
        """The true trunk heading (rad)."""
        return quat_yaw_rad(self.robot.data.qpos[3:7])

    def truth(self):
        """The simulator's ground truth (`semloco.robot.types.PrivilegedState`)."""
        return self.robot.privileged_state()

    def terrain_at(self, x_m: float, y_m: float) -> TerrainClass:
        return self.world.terrain_at(x_m, y_m)

    def extra_info(self) -> dict:
        return {}

    # --- cameras -----------------------------------------------------------------------------
    @property
    def camera(self) -> MujocoCamera:
        """The front camera, built on first use (and so never when only the physics runs)."""
        if self._camera is None:
            width, height = self.image_size
            self.world.paint_textures()
            m = self.world.model  # all that a frame draws (groups 0 to 2) is culled out of view,
            # but the trees: out of view, they still cast their shadows into it
            trees = self.world.trees.geoms if self.world.trees is not None else []
            cull = np.setdiff1d(np.flatnonzero(m.geom_group <= 2), trees)
            self._camera = MujocoCamera(
                m, self.robot.data, FRONT_CAMERA, width, height,
                geom_labels=self.world.geom_labels, background_label=self.world.background_label(),
                hfield_versions=self.world.hfield_versions, samples=self.camera_samples,
                cull_geoms=cull, cull_sites=np.flatnonzero(m.site_group <= 2),
                shadows=bool(m.vis.quality.shadowsize), fog=self.world.look is not None,
            )  # fmt: skip
        return self._camera

    def frame(self, labels: bool) -> CameraFrame:
        """The front camera's frame (with RUGD labels when asked for), through the camera's
        imaging when it has one (the labels are the scene's, untouched)."""
        frame = self.camera.read(labels=labels)
        if self.imaging is not None:
            speed_mps = float(np.hypot(*self.robot.data.qvel[:2]))  # the camera's own motion
            frame.rgb = self.imaging.apply(frame.rgb, speed_mps)
        return frame

    def render(self, mode: str | None, image: np.ndarray):
        """The chase camera's RGB (``"rgb_array"``), or MuJoCo's viewer (``"human"``)."""
        if mode == "rgb_array":
            if self._chase is None:
                self.world.paint_textures()
                self._chase = MujocoCamera(
                    self.world.model, self.robot.data, "chase", 640, 480,
                    hfield_versions=self.world.hfield_versions, cull_geoms=self.world.tile_geoms,
                    shadows=bool(self.world.model.vis.quality.shadowsize), fog=self.world.look is not None,
                )  # fmt: skip
            return self._chase.read().rgb
        if mode == "human":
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

    def close(self) -> None:
        for cam in (self._camera, self._chase):
            if cam is not None:
                cam.close()
        self._camera = self._chase = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


class UdpBackend:
    """A robot with no simulator behind it (see the module docstring).

    Parameters
    ----------
    robot : the robot (`semloco.robot.udp.client.A1UdpRobot`, or any `semloco.robot.Robot`).
    camera : its camera (`semloco.sensors.Camera`); None leaves the image black.
    stand_up_s : how long `place` takes to blend from the measured pose to standing.
    """

    privileged: ClassVar[bool] = False
    """Positions are the robot's own estimate: nobody judges the course or being stuck by them."""
    observes_after_failure: ClassVar[bool] = False
    """After a failure the link may be gone: the last image and zero proprioception."""
    render_modes: ClassVar[tuple[str, ...]] = ("rgb_array",)
    """``rgb_array``: the robot camera's last image."""
    recorder: ClassVar[None] = None
    """A robot keeps no failure records: it has no simulator state to replay them from."""

    def __init__(self, robot, camera=None, stand_up_s: float = 1.5):
        self.robot, self.camera, self.stand_up_s = robot, camera, float(stand_up_s)
        self.world = None

    def reseed(self, np_random: np.random.Generator) -> None:
        """Nothing on a robot is seeded."""

    def place(self, pose: Pose, controller: LocomotionController, timing: EnvTiming) -> None:
        """Stand up from the measured pose (blended) and balance, where the operator stood it;
        None: the first observation's IMU heading is the pose's."""
        if not stand_up_on(self.robot, controller, self.stand_up_s, timing.settle_s):
            raise RobotLinkError("stand-up did not finish")
        return None

    def run(
        self,
        ticks: int,
        controller: LocomotionController,
        odometry: Odometry,
        timing: EnvTiming,
        t0_s: float,
        skill: Skill | None = None,
        command: MotorCommand | None = None,
    ) -> tuple[TickFailure | None, float]:
        """Run ``ticks`` control ticks on the robot; a fall by the estimated trunk height (only
        while the controller runs) or a lost link, and the motors' own estimate of their work
        Σ|τ_est·q̇|·dt (J)."""
        dt_s, energy_j, tick = timing.control_dt_s, 0.0, 0
        with controller.one_thread:  # the ticks' BLAS on one thread, switched once
            try:
                for tick in range(ticks):
                    state = self.robot.read_state()
                    energy_j += float(np.abs(state.tau_est * state.dq).sum()) * dt_s
                    self.robot.apply(command if skill is None else controller.step(state, skill))
                    if skill is None:  # raw motor commands: no estimator runs, so no odometry
                        continue
                    odometry.advance(controller.diagnostics.velocity_world_mps, dt_s)
                    if controller.diagnostics.height_m < ESTIMATED_FALL_HEIGHT_M:
                        reason = f"estimated trunk height below {ESTIMATED_FALL_HEIGHT_M} m"
                        return TickFailure("fall", reason, t0_s + (tick + 1) * dt_s), energy_j
            except RobotLinkError as err:  # during `tick`: that many ticks were done
                return TickFailure("link", str(err), t0_s + tick * dt_s), energy_j
        return None, energy_j

    def position_xy(self, odometry: Odometry) -> tuple[float, float]:
        """The odometry's position (m)."""
        return float(odometry.xy_m[0]), float(odometry.xy_m[1])

    def heading_rad(self, odometry: Odometry, proprio: np.ndarray) -> float:
        """The odometry's heading (rad)."""
        return odometry.heading_rad(proprio)

    def truth(self):
        raise RuntimeError("a robot has no ground truth: only the simulator's backend has one")

    def terrain_at(self, x_m: float, y_m: float) -> None:
        """Nobody labels the real ground."""
        return None

    def extra_info(self) -> dict:
        stats = getattr(self.robot, "stats", None)
        return {"odometry": "estimated", "link": stats and stats.summary()}

    def frame(self, labels: bool) -> CameraFrame | None:
        """The camera's frame (RGB only: nobody labels the real ground), or None without one."""
        return None if self.camera is None else self.camera.read()

    def render(self, mode: str | None, image: np.ndarray):
        """The camera's last image (``"rgb_array"``)."""
        return image.copy() if mode == "rgb_array" else None

    def close(self) -> None:
        self.robot.close()
        if self.camera is not None:
            self.camera.close()


Backend = MujocoBackend | UdpBackend
