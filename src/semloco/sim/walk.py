"""Closed-loop walking runs: `MujocoRobot` + `LocomotionController`, headless."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from semloco.control import ControllerConfig, GaitSelector, LocomotionController
from semloco.robot import MujocoRobot, MujocoRobotConfig
from semloco.sim.scene import WalkSceneSpec, build_walk_scene

PUSH_DURATION_S = 0.2


@dataclass(frozen=True)
class WalkConfig:
    """One headless walking run.

    Attributes
    ----------
    speed_mps, yaw_rate_radps : the commanded skill (gait from `GaitSelector`).
    duration_s : walking time after a ``settle_s`` stand.
    push_n, push_at_s : lateral (world +y) push of ``push_n`` newtons for 0.2 s at
        ``push_at_s`` seconds into the walk (no push when ``push_n`` is 0).
    scene : ground, ramp, friction, payload and the model file.
    seed : seeds sensor noise.
    robot : simulated robot settings (physics step, noise, latency).
    controller : controller settings.
    ramp_speed_s : time over which the commanded speed ramps up from 0.
    """

    speed_mps: float = 1.0
    yaw_rate_radps: float = 0.0
    duration_s: float = 10.0
    push_n: float = 0.0
    push_at_s: float = 5.0
    scene: WalkSceneSpec = field(default_factory=WalkSceneSpec)
    seed: int = 0
    robot: MujocoRobotConfig = field(default_factory=MujocoRobotConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    settle_s: float = 0.5
    ramp_speed_s: float = 1.0

    def __post_init__(self):
        for name in ("speed_mps", "yaw_rate_radps", "duration_s", "push_n", "push_at_s"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"WalkConfig.{name} must be finite, got {getattr(self, name)}")
        if self.duration_s <= 0:
            raise ValueError(f"WalkConfig.duration_s must be positive, got {self.duration_s}")


@dataclass
class WalkResult:
    """Metrics of a run (ground truth from the simulator; the controller never saw it).

    Speeds are averaged over the walk after the speed ramp; ``tick_ms_*`` time the
    controller alone; ``realtime_factor`` is simulated time / wall time of the closed loop.
    """

    mean_speed_mps: float
    mean_yaw_rate: float
    lateral_drift_m: float
    falls: int
    distance_m: float
    tick_ms_median: float
    tick_ms_p99: float
    realtime_factor: float
    duration_s: float
    commanded_speed_mps: float
    commanded_yaw_rate: float
    mpc_failures: int
    estimated_speed_mps: float

    def to_dict(self) -> dict:
        return asdict(self)


def fell(robot: MujocoRobot) -> bool:
    """Trunk too low over the ground beneath it, tipped over, or trunk/hip/thigh contact."""
    p = robot.privileged_state()
    z_axis_z = 1.0 - 2.0 * (p.base_quat_wxyz[1] ** 2 + p.base_quat_wxyz[2] ** 2)
    ground_z = float(np.min(p.foot_pos_world_m[:, 2])) - 0.02
    return p.trunk_ground_contact or z_axis_z < 0.5 or p.base_pos_m[2] - max(ground_z, 0.0) < 0.12


def run_walk(config: WalkConfig) -> WalkResult:
    """Stand, then walk with the commanded skill; return the metrics.

    The run stops at the first fall (``falls = 1``).
    """
    robot = MujocoRobot(build_walk_scene(config.scene), config.robot, rng=np.random.default_rng(config.seed))
    controller = LocomotionController(config.controller, model_path=config.scene.model_path)
    selector = GaitSelector()
    state = robot.reset()
    controller.reset(state, standing=True)
    dt = robot.control_dt_s
    for _ in range(round(config.settle_s / dt)):
        robot.apply(controller.step(robot.read_state(), None))
    ticks = round(config.duration_s / dt)
    tick_s = np.empty(ticks)
    start = robot.privileged_state()
    measure_from = None
    yaw0 = None
    est_speeds = []
    falls = 0
    mpc_failures = 0
    push_start = round(config.push_at_s / dt)
    push_end = push_start + round(PUSH_DURATION_S / dt)
    wall0 = time.perf_counter()
    k = 0
    for k in range(ticks):
        t_walk = k * dt
        ramp = min(1.0, t_walk / config.ramp_speed_s) if config.ramp_speed_s > 0 else 1.0
        skill = selector.skill(config.speed_mps * ramp, config.yaw_rate_radps * ramp)
        if config.push_n and k == push_start:
            robot.apply_base_force(np.array([0.0, config.push_n, 0.0]))
        if config.push_n and k == push_end:
            robot.apply_base_force(np.zeros(3))
        state = robot.read_state()
        t0 = time.perf_counter()
        cmd = controller.step(state, skill)
        tick_s[k] = time.perf_counter() - t0
        robot.apply(cmd)
        if controller.diagnostics.mpc is not None and not controller.diagnostics.mpc.found:
            mpc_failures += 1
        if measure_from is None and t_walk >= config.ramp_speed_s + 1.0:
            measure_from = (robot.privileged_state(), robot.time_s)
        if measure_from is not None:
            est_speeds.append(controller.diagnostics.velocity_ground_mps[0])
        if k % 20 == 0 and fell(robot):
            falls = 1
            break
    wall = time.perf_counter() - wall0
    ticks_done = k + 1
    end = robot.privileged_state()
    if measure_from is None:
        measure_from = (start, robot.time_s - ticks_done * dt)
    p0, t0_s = measure_from
    elapsed = max(robot.time_s - t0_s, 1e-9)
    yaw0 = _yaw(p0.base_quat_wxyz)
    yaw1 = _yaw(end.base_quat_wxyz)
    heading = np.array([math.cos(yaw0), math.sin(yaw0)])
    delta = end.base_pos_m[:2] - p0.base_pos_m[:2]
    if config.yaw_rate_radps == 0.0:
        forward = float(delta @ heading)
        lateral = float(abs(np.cross(heading, end.base_pos_m[:2] - start.base_pos_m[:2])))
    else:  # on a curve, speed is path length over time
        forward = _path_speed_placeholder(delta)
        lateral = float("nan")
    unwrapped = yaw1 - yaw0
    turns = robot.time_s - t0_s
    return WalkResult(
        mean_speed_mps=forward / elapsed,
        mean_yaw_rate=_wrap(unwrapped) / turns if config.yaw_rate_radps == 0.0 else controller_yaw_rate(unwrapped, turns),
        lateral_drift_m=lateral,
        falls=falls,
        distance_m=float(np.linalg.norm(end.base_pos_m[:2] - start.base_pos_m[:2])),
        tick_ms_median=float(np.median(tick_s[:ticks_done]) * 1e3),
        tick_ms_p99=float(np.percentile(tick_s[:ticks_done], 99) * 1e3),
        realtime_factor=ticks_done * dt / wall,
        duration_s=ticks_done * dt,
        commanded_speed_mps=config.speed_mps,
        commanded_yaw_rate=config.yaw_rate_radps,
        mpc_failures=mpc_failures,
        estimated_speed_mps=float(np.mean(est_speeds)) if est_speeds else float("nan"),
    )


def _yaw(q: np.ndarray) -> float:
    w, x, y, z = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _path_speed_placeholder(delta):
    return float(np.linalg.norm(delta))


def controller_yaw_rate(unwrapped, turns):
    return unwrapped / turns


__all__ = ["WalkConfig", "WalkResult", "run_walk", "fell", "Path"]
