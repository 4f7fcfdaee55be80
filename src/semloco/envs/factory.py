"""The env ids' entry points: each composes one `SemlocoEnv` from a task and a backend.

================================  ==========================  ===================================
id                                task                        backend
================================  ==========================  ===================================
``semloco/A1Terrain-v0``          `TrailTask` (``trail=``)    `MujocoBackend` on the trail's
``semloco/A1TerrainMotor-v0``     the same, ``"motor"``       `TiledWorld`; with ``robot=URL``
                                  actions                     (or a `Robot`): `UdpBackend`
``semloco/A1Field-v0``            `FieldTask` (``field=``)    the same, on the field's world
================================  ==========================  ===================================

Every option is a field of `EnvConfig` (an unknown keyword is an error naming it), plus
``robot=``, ``camera=`` (the robot's `Camera`; in simulation only the on/off switch),
``config=``, ``render_mode=``, on a robot ``stand_up_s=``, and on a field ``field=``,
``max_failures=`` and ``field_world=``. On a robot only `ROBOT_OPTIONS` apply; the simulator's
settings are refused by name.
"""

from __future__ import annotations

from pathlib import Path

from semloco.control import ControllerConfig, LocomotionController
from semloco.envs.backends import MujocoBackend, UdpBackend
from semloco.envs.config import EnvConfig, EnvTiming
from semloco.envs.env import SemlocoEnv
from semloco.envs.looks import draw_look
from semloco.envs.tasks import PUT_BACK_MARGIN_M, FieldTask, TrailTask
from semloco.robot import MujocoRobotConfig
from semloco.robot.udp.client import A1UdpRobot
from semloco.sim.pairing import matched_controller
from semloco.sim.world_robot import robot_on_world
from semloco.terrain import TrailSpec, load_catalogue, load_trail
from semloco.terrain.field import FieldSpec, load_field
from semloco.terrain.layouts import FieldLayout, FieldWorldConfig, TrailLayout
from semloco.terrain.world import TiledWorld

ROBOT_OPTIONS = (
    "action_mode",
    "image_size",
    "failure_penalty",
    "max_episode_s",
    "timing",
    "controller_config",
)
"""The `EnvConfig` settings a robot uses; ``trail`` is ignored, the others need the simulator."""

TRAIL_ONLY_OPTIONS = ("trail", "world_config")
"""Settings of a trail that a field env refuses by name."""

FIELD_MAX_FAILURES = 10
"""Failures a simulated field env puts back before one ends the episode."""


def make_terrain_env(robot=None, camera=None, *, config=None, render_mode=None, **options) -> SemlocoEnv:
    """The trail task (``semloco/A1Terrain-v0``): in simulation, or with ``robot=`` (a
    ``udp://HOST:PORT`` URL or a `semloco.robot.Robot`) on that robot.

    ``camera`` is the robot's `Camera`; without ``robot=`` it may only be the simulated env's
    own switch (True / False: render the front camera or not).
    """
    if robot is None:
        cfg = _sim_config(config, options, camera)
        catalogue = load_catalogue(cfg.catalogue_path)
        trail = cfg.trail if isinstance(cfg.trail, TrailSpec) else load_trail(cfg.trail, catalogue)
        layout = TrailLayout(trail, catalogue, cfg.terrain_seed, cfg.world_config)
        task = TrailTask(trail, width_m=layout.config.width_m, start_x_m=layout.config.start_x_m)
        return _simulated(task, layout, cfg, 0, render_mode)
    cfg = _robot_config(config, options)
    return _on_robot(TrailTask(None), robot, camera, cfg, 0, render_mode, options.get("stand_up_s"))


def make_field_env(
    robot=None,
    camera=None,
    *,
    field: str | Path | FieldSpec = "road_around_deep_grass",
    max_failures: int | None = None,
    field_world: FieldWorldConfig | None = None,
    config=None,
    render_mode=None,
    **options,
) -> SemlocoEnv:
    """The field task (``semloco/A1Field-v0``): reach ``field``'s goal, in simulation or with
    ``robot=`` on that robot (``camera`` as `make_terrain_env`).

    ``max_failures`` (default `FIELD_MAX_FAILURES` in simulation) failures are put back by the
    env before one ends the episode; on a robot it must be 0: only its operator can put it
    back. ``field_world`` is the simulated field's window geometry and what its feet stand on
    (``FieldWorldConfig(foot_contact="surface")``: plates on the continuous ground).
    """
    trail_only = sorted(set(options) & set(TRAIL_ONLY_OPTIONS))
    if trail_only:
        raise TypeError(f"{', '.join(trail_only)} belong to trails; a field env takes field=")
    if options.get("action_mode", config.action_mode if config else "speed") == "motor":
        raise ValueError("a field env is steered by skills: action_mode must be 'speed' or 'skill'")
    if robot is None:
        cfg = _sim_config(config, options, camera)
        catalogue = load_catalogue(cfg.catalogue_path)
        spec = field if isinstance(field, FieldSpec) else load_field(field, catalogue)
        layout = FieldLayout(spec, catalogue, cfg.terrain_seed, field_world)
        budget = FIELD_MAX_FAILURES if max_failures is None else max_failures
        return _simulated(FieldTask(spec, start_margin_m=PUT_BACK_MARGIN_M), layout, cfg, budget, render_mode)
    if max_failures not in (None, 0):
        raise ValueError(
            f"max_failures={max_failures!r}: on a robot a failure ends the episode (the "
            "operator puts it back and calls reset), so max_failures must be 0"
        )
    cfg = _robot_config(config, options)
    spec = field if isinstance(field, FieldSpec) else load_field(field, load_catalogue())
    task = FieldTask(spec, start_margin_m=0.0)
    return _on_robot(task, robot, camera, cfg, 0, render_mode, options.get("stand_up_s"))


def _sim_config(config, options: dict, camera) -> EnvConfig:
    if camera is not None:
        if not isinstance(camera, bool):
            raise ValueError("camera= is for robot=; the simulator renders its own camera")
        options = {**options, "camera": camera}
    return EnvConfig.from_options(config, options, also_accepted=("config", "render_mode"))


def _simulated(task, layout, cfg: EnvConfig, max_failures: int, render_mode) -> SemlocoEnv:
    """The task on the simulated A1 in ``layout``'s world, every setting from ``cfg``."""
    timing = cfg.timing or EnvTiming()
    # without the camera nothing renders: the textures and the GL context wait for first use
    look, imaging = draw_look(cfg.looks, cfg.terrain_seed, cfg.appearance_path)
    world = TiledWorld(layout, model_path=cfg.model_path, textures=bool(cfg.camera), look=look)
    rc = cfg.robot_config or MujocoRobotConfig(control_dt_s=timing.control_dt_s, profile=cfg.profile)
    if rc.control_dt_s != timing.control_dt_s:
        raise ValueError(f"robot control_dt_s={rc.control_dt_s} differs from the env's {timing.control_dt_s}")
    robot, drag = robot_on_world(world, rc)
    cc = cfg.controller_config or ControllerConfig(control_dt_s=timing.control_dt_s)
    controller = matched_controller(robot, cc, model_path=cfg.model_path)
    backend = MujocoBackend(world, robot, drag, cfg.image_size, cfg.camera_samples, imaging)
    return SemlocoEnv(
        task,
        backend,
        controller,
        config=cfg,
        timing=timing,
        max_failures=max_failures,
        render_mode=render_mode,
    )


def _robot_config(config, options: dict) -> EnvConfig:
    settings = {k: v for k, v in options.items() if k != "stand_up_s"}
    cfg = EnvConfig.from_options(
        config, settings, also_accepted=("robot", "camera", "config", "render_mode", "stand_up_s")
    )
    sim_only = sorted({*settings, *cfg.changed_fields()} - {*ROBOT_OPTIONS, "trail"})
    if sim_only:
        raise ValueError(f"options {sim_only} need the simulator; not with robot=")
    return cfg


def _on_robot(task, robot, camera, cfg: EnvConfig, max_failures: int, render_mode, stand_up_s) -> SemlocoEnv:
    """The task on a robot with no simulator behind it (a URL or a `Robot`)."""
    robot = A1UdpRobot.from_url(robot) if isinstance(robot, str) else robot
    timing = cfg.timing or EnvTiming(control_dt_s=robot.control_dt_s)
    controller = LocomotionController(
        cfg.controller_config or ControllerConfig(control_dt_s=timing.control_dt_s)
    )
    backend = UdpBackend(robot, camera, stand_up_s=1.5 if stand_up_s is None else stand_up_s)
    return SemlocoEnv(
        task,
        backend,
        controller,
        config=cfg,
        timing=timing,
        max_failures=max_failures,
        render_mode=render_mode,
    )
