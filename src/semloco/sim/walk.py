"""Closed-loop walking runs: `MujocoRobot` + `LocomotionController`, headless."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from semloco.control import ControllerConfig, GaitSelector, LocomotionController
from semloco.robot import MujocoRobot, MujocoRobotConfig, PrivilegedState
from semloco.robot.geometry import quat_yaw_rad
from semloco.sim.failures import fall_reason
from semloco.sim.pairing import matched_controller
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
    settle_s : standing time before walking.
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
    """Metrics of a run, from simulator ground truth (the controller never saw it).

    Attributes
    ----------
    mean_speed_mps : mean forward speed along the current heading, measured from one second
        after the speed ramp to the end (over the second half of runs shorter than that).
    mean_yaw_rate : mean turning rate over the same window (rad/s).
    lateral_drift_m : sideways distance from the starting line at the end (straight runs;
        ``None`` when turning).
    falls : 1 if the robot fell (the run stops there), else 0.
    distance_m : path length of the trunk over the ground.
    tick_ms_median, tick_ms_p99 : `LocomotionController.step` time, MPC solve included.
    realtime_factor : simulated time / wall time of the whole closed loop (physics too).
    estimated_speed_mps : the controller's own velocity estimate over the same window.
    profile : the simulated robot that walked (`semloco.robot.profiles`).

    The windowed figures are ``None`` when the run was too short to sample any.
    """

    mean_speed_mps: float | None
    mean_yaw_rate: float | None
    lateral_drift_m: float | None
    falls: int
    distance_m: float
    tick_ms_median: float
    tick_ms_p99: float
    realtime_factor: float
    duration_s: float
    commanded_speed_mps: float
    commanded_yaw_rate: float
    estimated_speed_mps: float | None
    mpc_failures: int
    fall_time_s: float | None = None
    profile: str | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def fell(robot: MujocoRobot, truth: PrivilegedState | None = None) -> bool:
    """Whether the robot has fallen, by `semloco.sim.failures.fall_reason` (the one rule)."""
    return fall_reason(truth if truth is not None else robot.privileged_state()) is not None


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


SAMPLE_EVERY = 10
"""Ground-truth metrics are sampled every this many control ticks (25 ms)."""


@dataclass
class _Track:
    """Ground-truth sums of a walk, sampled every `SAMPLE_EVERY` ticks."""

    last_pos: np.ndarray
    last_yaw: float
    path_m: float = 0.0
    yaw_turned_rad: float = 0.0
    forward_sum_mps: float = 0.0
    est_forward_sum_mps: float = 0.0
    n_samples: int = 0

    def sample(self, truth: PrivilegedState, est_forward_mps: float, measure: bool) -> None:
        """Add the path since the last sample; inside the window also speed and turning."""
        yaw = quat_yaw_rad(truth.base_quat_wxyz)
        self.path_m += float(np.linalg.norm(truth.base_pos_m[:2] - self.last_pos[:2]))
        if measure:
            heading = np.array([math.cos(yaw), math.sin(yaw)])
            self.forward_sum_mps += float(truth.base_lin_vel_world_mps[:2] @ heading)
            self.est_forward_sum_mps += est_forward_mps
            self.yaw_turned_rad += _wrap(yaw - self.last_yaw)
            self.n_samples += 1
        self.last_pos, self.last_yaw = truth.base_pos_m.copy(), yaw


@dataclass
class _Loop:
    """What the walking loop counted: ticks run, the fall, MPC failures, tick times."""

    done: int
    falls: int
    fall_time_s: float | None
    mpc_failures: int
    tick_s: np.ndarray


def _stand(config: WalkConfig) -> tuple[MujocoRobot, LocomotionController]:
    """Build the scene and the controller, and stand for ``settle_s``."""
    robot = MujocoRobot(build_walk_scene(config.scene), config.robot, rng=np.random.default_rng(config.seed))
    controller = matched_controller(robot, config.controller, model_path=config.scene.model_path)
    controller.reset(robot.reset(), standing=True)
    dt = robot.control_dt_s
    for _ in range(round(config.settle_s / dt)):
        robot.apply(controller.step(robot.read_state(), None))
    return robot, controller


def _walk(robot: MujocoRobot, controller: LocomotionController, config: WalkConfig, track: _Track) -> _Loop:
    """The closed loop: speed ramp, push, one controller step per tick, until a fall or the end."""
    selector = GaitSelector()
    dt = robot.control_dt_s
    ticks = round(config.duration_s / dt)
    ramp_ticks = round(config.ramp_speed_s / dt)
    # judge the walk after the speed ramp and a second of settling (the second half of a short run)
    measure_from = min(ramp_ticks + round(1.0 / dt), ticks // 2)
    push_on = round(config.push_at_s / dt) if config.push_n else -1
    push_off = push_on + round(PUSH_DURATION_S / dt)
    full_skill = selector.skill(config.speed_mps, config.yaw_rate_radps)
    tick_s = np.empty(ticks)
    falls, fall_time, mpc_failures = 0, None, 0
    k = -1
    with controller.one_thread:  # the ticks' BLAS on one thread, switched once
        for k in range(ticks):
            if k < ramp_ticks:
                ramp = k / ramp_ticks
                skill = selector.skill(config.speed_mps * ramp, config.yaw_rate_radps * ramp)
            else:
                skill = full_skill
            if k == push_on:
                robot.apply_base_force(np.array([0.0, config.push_n, 0.0]))
            elif k == push_off:
                robot.apply_base_force(np.zeros(3))
            state = robot.read_state()
            t0 = time.perf_counter()
            cmd = controller.step(state, skill)
            tick_s[k] = time.perf_counter() - t0
            robot.apply(cmd)
            diag = controller.diagnostics
            if diag.mpc is not None and not diag.mpc.found:
                mpc_failures += 1
            if k % SAMPLE_EVERY:
                continue
            truth = robot.privileged_state()
            track.sample(truth, float(diag.velocity_ground_mps[0]), measure=k >= measure_from)
            if fall_reason(truth) is not None:
                falls, fall_time = 1, round((k + 1) * dt, 4)
                break
    done = k + 1
    return _Loop(done, falls, fall_time, mpc_failures, tick_s[:done])


def run_walk(config: WalkConfig) -> WalkResult:
    """Stand for ``settle_s``, then walk under the commanded skill; return the metrics.

    The controller sees only `RobotState`; pushes are applied to the simulator directly. The
    run stops at the first fall (`semloco.sim.failures.fall_reason`).
    """
    robot, controller = _stand(config)
    dt = robot.control_dt_s
    start = robot.privileged_state()
    heading0 = quat_yaw_rad(start.base_quat_wxyz)
    track = _Track(last_pos=start.base_pos_m.copy(), last_yaw=heading0)
    wall0 = time.perf_counter()
    loop = _walk(robot, controller, config, track)
    wall = time.perf_counter() - wall0
    done, n_samples = loop.done, track.n_samples
    end = robot.privileged_state()
    window_s = max(n_samples * SAMPLE_EVERY * dt, 1e-9)
    lateral = None
    if config.yaw_rate_radps == 0.0:
        d = end.base_pos_m[:2] - start.base_pos_m[:2]
        lateral = abs(-math.sin(heading0) * d[0] + math.cos(heading0) * d[1])
    return WalkResult(
        mean_speed_mps=track.forward_sum_mps / n_samples if n_samples else None,
        mean_yaw_rate=track.yaw_turned_rad / window_s if n_samples else None,
        lateral_drift_m=lateral,
        falls=loop.falls,
        distance_m=track.path_m,
        tick_ms_median=float(np.median(loop.tick_s) * 1e3),
        tick_ms_p99=float(np.percentile(loop.tick_s, 99) * 1e3),
        realtime_factor=done * dt / wall,
        duration_s=done * dt,
        commanded_speed_mps=config.speed_mps,
        commanded_yaw_rate=config.yaw_rate_radps,
        estimated_speed_mps=track.est_forward_sum_mps / n_samples if n_samples else None,
        mpc_failures=loop.mpc_failures,
        fall_time_s=loop.fall_time_s,
        profile=config.robot.profile_name,
    )
