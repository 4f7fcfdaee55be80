"""Policies that steer to a goal on a field (``semloco/A1Field-v0``, `semloco.envs.tasks.FieldTask`).

==================  =========================================  ==============================
name                speed                                      heading
==================  =========================================  ==============================
straight-to-goal    learned from the camera (the region ahead)  towards the goal (odometry)
navigator           the local speed map along the chosen arc    the arc of least estimated
                                                               time to the goal
field-planner       privileged: the true class's safe speed     privileged: A* over the true
                                                               per-class time cost
planner-route       learned from the camera (the region ahead)  the field-planner's (privileged)
==================  =========================================  ==============================

`SpeedMapNavigator` uses only what a real robot has: the camera frame, the IMU's attitude, the
odometry (``info["odom_*"]``) and the goal in the body frame (``obs["goal"]``). Each skill
period it projects the learned speed map of the frame onto the ground
(`semloco.perception.ground_map`), keeps it in a small local map over the last frames, scores
candidate arcs (constant yaw rates held for ``horizon_s``, walked at the speeds the map holds
along them) by the estimated time to the goal — the arc's time plus the time from its end to
the goal over the local map (`cost_to_go`: the fastest way on a grid whose cells are walked at
the speeds seen there, ground not seen lately at ``unknown_speed_mps``) — and walks the best one
at the mean speed of the map over the stretch of it just ahead. The gait comes from the
selector. `FieldPlanner` is the privileged upper bound: it reads the true field and the true
pose.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS, GaitSelector, Skill
from semloco.perception.ground_map import (
    CameraMount,
    LocalSpeedMap,
    attitude_rp,
    ground_points,
    speed_map_pixels,
)
from semloco.policies.planner import widened_pace
from semloco.policies.skills import SkillPolicy, model_image_size, skill_action

_QUAT = slice(24, 28)  # the IMU quaternion in ``proprio``


def approach_speed(goal_b: np.ndarray, speed_mps: float, cone_deg: float) -> float:
    """The final approach's speed: ``speed_mps`` while the goal (``goal_b``: forward, left; m)
    lies within ``cone_deg`` of the heading, else the slowest, whose turning circle is smallest
    (a goal passed or abeam is turned to, not circled)."""
    off_deg = abs(math.degrees(math.atan2(float(goal_b[1]), float(goal_b[0]))))
    return float(speed_mps) if off_deg <= cone_deg else float(SPEED_CLIP_MPS[0])


def goal_yaw_rate(goal_b: np.ndarray, gain: float, limit_radps: float) -> float:
    """Yaw rate (rad/s) that turns towards a goal at ``goal_b`` (forward, left; m)."""
    return float(np.clip(gain * math.atan2(float(goal_b[1]), float(goal_b[0])), -limit_radps, limit_radps))


@dataclass(frozen=True)
class NavigatorConfig:
    """Settings of `SpeedMapNavigator`.

    Attributes
    ----------
    yaw_rates_radps : the candidate arcs' yaw rates.
    horizon_s, step_s : how long each arc is walked in the estimate, and its time step.
    unknown_speed_mps : speed assumed on ground no recent frame saw (optimistic: unseen ground
        is worth a look).
    plan_cell_m, plan_margin_m : the cost-to-go grid's spacing and how far it reaches beyond
        the box around the robot and the goal.
    clearance_m : the cost-to-go walks each cell at the slowest speed seen within this of it:
        the trunk a little off a slow patch still has its feet in it.
    switch_penalty_s : added to every arc but the last one chosen, against dithering.
    region_m : stretch of the chosen arc (distance along it, m) whose mean speed is commanded.
    map_cell_m, memory_frames, max_range_m : the local map's grid, how many frames it keeps a
        cell, and how far from the trunk projected pixels still count (within the 6 m of
        ground a field's window of tiles (`semloco.terrain.layouts.FieldLayout`) always shows).
    goal_gain, final_approach_m : within ``final_approach_m`` of the goal the navigator turns
        straight at it with this gain (rad/s per rad).
    approach_cone_deg : in the final approach the slowest speed (the smallest turning circle)
        while the goal lies more than this off the heading; within it, the map's speed ahead.
    """

    yaw_rates_radps: tuple[float, ...] = (-0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6)
    horizon_s: float = 2.0
    step_s: float = 0.25
    unknown_speed_mps: float = 1.0
    plan_cell_m: float = 0.5
    plan_margin_m: float = 6.0
    clearance_m: float = 0.5
    switch_penalty_s: float = 0.3
    region_m: tuple[float, float] = (0.4, 1.4)
    map_cell_m: float = 0.25
    memory_frames: int = 30
    max_range_m: float = 5.0
    goal_gain: float = 1.5
    final_approach_m: float = 2.0
    approach_cone_deg: float = 20.0

    def __post_init__(self):
        if not self.yaw_rates_radps or any(not math.isfinite(w) for w in self.yaw_rates_radps):
            raise ValueError(f"yaw_rates_radps must be finite and non-empty, got {self.yaw_rates_radps}")
        if not (0 < self.step_s <= self.horizon_s):
            raise ValueError(f"need 0 < step_s ≤ horizon_s, got {self.step_s}, {self.horizon_s}")
        if not (self.unknown_speed_mps > 0 and self.plan_cell_m > 0 and self.plan_margin_m >= 0):
            raise ValueError("unknown_speed_mps and plan_cell_m must be > 0, plan_margin_m ≥ 0")
        if not 0 <= self.region_m[0] < self.region_m[1]:
            raise ValueError(f"region_m must be (near, far) with 0 ≤ near < far, got {self.region_m}")
        if not 0 <= self.approach_cone_deg <= 180:
            raise ValueError(f"approach_cone_deg must lie in [0, 180], got {self.approach_cone_deg}")


class SpeedMapNavigator(SkillPolicy):
    """Steers by the learned speed map (see the module docstring); robot-only inputs.

    Parameters
    ----------
    name : the policy's name in results.
    speed_policy : a `semloco.perception.policy.SpeedPolicy` (or anything with
        ``speed_map(image) -> (h, w)``, ``__call__(image) -> speed``, ``image_size`` and
        ``crop_top_frac``).
    config : the navigator's settings.
    mount : the camera's intrinsics and mounting (default: the A1's front camera).
    """

    kind: ClassVar[str] = "navigator"

    def __init__(
        self,
        name: str,
        speed_policy,
        config: NavigatorConfig | None = None,
        mount: CameraMount | None = None,
        selector: GaitSelector | None = None,
    ):
        super().__init__(name, selector or GaitSelector())
        self.speed_fn, self.config, self.mount = (
            speed_policy,
            config or NavigatorConfig(),
            mount or CameraMount(),
        )
        self.local_map = LocalSpeedMap(self.config.map_cell_m, self.config.memory_frames)
        self._pixels: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}  # map shape → (U, V)
        self.reset(None)

    @property
    def image_size(self) -> tuple[int, int]:
        return model_image_size(self.speed_fn)

    def reset(self, env) -> None:
        self.local_map.reset()
        self._last_arc = self.config.yaw_rates_radps.index(min(self.config.yaw_rates_radps, key=abs))
        self._base_height_m = self.selector.gait(SPEED_CLIP_MPS[0]).base_height_m
        self.last_arc_costs_s = np.zeros(len(self.config.yaw_rates_radps))

    def speed_of(self, obs, info):  # the speed comes with the arc in __call__
        return float(self.speed_fn(obs["image"]))

    def __call__(self, obs, info):
        pose = (float(info["odom_x_m"]), float(info["odom_y_m"]), float(info["odom_heading_rad"]))
        self._see(obs, pose)
        goal_b = np.asarray(obs["goal"], float)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        goal = (pose[0] + c * goal_b[0] - s * goal_b[1], pose[1] + s * goal_b[0] + c * goal_b[1])
        cfg = self.config
        if math.hypot(*goal_b) <= cfg.final_approach_m:
            yaw = goal_yaw_rate(goal_b, cfg.goal_gain, max(map(abs, cfg.yaw_rates_radps)))
            straight = self._arc(pose, 0.0, goal)[0]
            speed = approach_speed(goal_b, self._region_speed(obs, straight), cfg.approach_cone_deg)
        else:
            to_go = cost_to_go(self.local_map, pose[:2], goal, cfg)
            arcs = [self._arc(pose, w, goal, to_go) for w in cfg.yaw_rates_radps]
            costs = np.array([a[1] for a in arcs]) + cfg.switch_penalty_s
            costs[self._last_arc] -= cfg.switch_penalty_s
            self.last_arc_costs_s = costs
            self._last_arc = int(np.argmin(costs))
            speed, yaw = self._region_speed(obs, arcs[self._last_arc][0]), cfg.yaw_rates_radps[self._last_arc]
        gait = self.selector.gait(speed)
        self._base_height_m = gait.base_height_m
        return skill_action(Skill(speed, float(yaw), gait))

    # --- parts -----------------------------------------------------------------------------------
    def _see(self, obs: dict, pose: tuple[float, float, float]) -> None:
        """Project this frame's speed map onto the ground and write it into the local map."""
        speeds = np.asarray(self.speed_fn.speed_map(obs["image"]), float)
        image_size = tuple(self.speed_fn.image_size)
        if speeds.shape not in self._pixels:  # the same for every frame of one model
            crop = float(getattr(self.speed_fn, "crop_top_frac", 0.0))
            self._pixels[speeds.shape] = speed_map_pixels(image_size, speeds.shape, crop)
        U, V = self._pixels[speeds.shape]
        roll, pitch = attitude_rp(np.asarray(obs["proprio"], float)[_QUAT])
        points, valid = ground_points(
            self.mount, image_size, U, V, self._base_height_m, roll, pitch, self.config.max_range_m
        )
        x, y, heading = pose
        c, s = math.cos(heading), math.sin(heading)
        p = points[valid]
        world = np.column_stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]])
        self.local_map.add(world, speeds.ravel()[valid])

    def _arc(self, pose, yaw_rate: float, goal, to_go=None) -> tuple[list[tuple[float, float]], float]:
        """Walk one arc through the local map: its points ``(distance along it, speed)`` and
        the estimated time to the goal (s) through its end (``to_go``: a `CostToGo`; None:
        the straight distance at the unknown speed)."""
        cfg = self.config
        x, y, heading = pose
        travelled, samples = 0.0, []
        t = 0.0
        while t < cfg.horizon_s - 1e-9:
            seen = self.local_map.speed_at(x, y)
            v = float(np.clip(cfg.unknown_speed_mps if seen is None else seen, *SPEED_CLIP_MPS))
            samples.append((travelled, seen))
            if math.hypot(goal[0] - x, goal[1] - y) <= v * cfg.step_s:
                return samples, t + math.hypot(goal[0] - x, goal[1] - y) / v
            x, y = x + v * cfg.step_s * math.cos(heading), y + v * cfg.step_s * math.sin(heading)
            heading += yaw_rate * cfg.step_s
            travelled += v * cfg.step_s
            t += cfg.step_s
        rest = (
            math.hypot(goal[0] - x, goal[1] - y) / cfg.unknown_speed_mps if to_go is None else to_go.at(x, y)
        )
        return samples, t + rest

    def _region_speed(self, obs: dict, samples) -> float:
        """The mean speed the map holds over `NavigatorConfig.region_m` of an arc; where it holds
        none, the speed policy's own (its region just ahead in the frame)."""
        near, far = self.config.region_m
        seen = [v for d, v in samples if near <= d <= far and v is not None]
        speed = float(np.mean(seen)) if seen else float(self.speed_fn(obs["image"]))
        return float(np.clip(speed, *SPEED_CLIP_MPS))


@dataclass(frozen=True)
class CostToGo:
    """Time to the goal (s) from each cell of a grid (origin at its corner, ``cell_m`` apart)."""

    origin_m: tuple[float, float]
    cell_m: float
    seconds: np.ndarray  # (ny, nx)

    def at(self, x_m: float, y_m: float) -> float:
        ny, nx = self.seconds.shape
        i = min(max(int((x_m - self.origin_m[0]) // self.cell_m), 0), nx - 1)
        j = min(max(int((y_m - self.origin_m[1]) // self.cell_m), 0), ny - 1)
        return float(self.seconds[j, i])


def cost_to_go(local_map: LocalSpeedMap, robot_xy_m, goal_xy_m, config: NavigatorConfig) -> CostToGo:
    """Dijkstra from the goal over a grid around the robot and the goal (8 neighbours): each
    cell walked at the speed the local map holds there (the slowest within ``clearance_m``),
    unseen ones at ``unknown_speed_mps``."""
    cell, margin = config.plan_cell_m, config.plan_margin_m
    lo = np.minimum(robot_xy_m, goal_xy_m) - margin
    hi = np.maximum(robot_xy_m, goal_xy_m) + margin
    nx, ny = (int(v) + 1 for v in np.ceil((hi - lo) / cell))
    pace = np.empty((ny, nx))
    for j in range(ny):
        for i in range(nx):
            seen = local_map.speed_at(lo[0] + (i + 0.5) * cell, lo[1] + (j + 0.5) * cell)
            speed = config.unknown_speed_mps if seen is None else seen
            pace[j, i] = 1.0 / float(np.clip(speed, *SPEED_CLIP_MPS))
    pace = widened_pace(pace, round(config.clearance_m / cell))
    seconds = np.full((ny, nx), np.inf)
    gi = min(max(int((goal_xy_m[0] - lo[0]) // cell), 0), nx - 1)
    gj = min(max(int((goal_xy_m[1] - lo[1]) // cell), 0), ny - 1)
    seconds[gj, gi] = 0.0
    frontier = [(0.0, gj, gi)]
    steps = [(dj, di, cell * math.hypot(dj, di)) for dj in (-1, 0, 1) for di in (-1, 0, 1) if dj or di]
    while frontier:
        t, j, i = heapq.heappop(frontier)
        if t > seconds[j, i]:
            continue
        for dj, di, length in steps:
            b, a = j + dj, i + di
            if 0 <= b < ny and 0 <= a < nx:
                nt = t + 0.5 * length * (pace[j, i] + pace[b, a])
                if nt < seconds[b, a]:
                    seconds[b, a] = nt
                    heapq.heappush(frontier, (nt, b, a))
    return CostToGo((float(lo[0]), float(lo[1])), cell, seconds)


class StraightToGoal(SkillPolicy):
    """The learned speed from the camera, heading straight for the goal (odometry only); within
    ``final_approach_m`` of it, the slowest speed unless the goal lies within
    ``approach_cone_deg`` ahead (as `SpeedMapNavigator`, `approach_speed`)."""

    kind: ClassVar[str] = "straight-to-goal"

    def __init__(
        self,
        name: str,
        speed_fn,
        selector: GaitSelector | None = None,
        gain: float = 1.5,
        final_approach_m: float = 2.0,
        approach_cone_deg: float = 20.0,
    ):
        super().__init__(name, selector or GaitSelector())
        self.speed_fn, self.gain, self.final_approach_m = speed_fn, float(gain), float(final_approach_m)
        self.approach_cone_deg = float(approach_cone_deg)

    @property
    def image_size(self) -> tuple[int, int]:
        return model_image_size(self.speed_fn)

    def speed_of(self, obs, info):
        return float(self.speed_fn(obs["image"]))

    def __call__(self, obs, info):
        goal_b = np.asarray(obs["goal"], float)
        speed = float(np.clip(self.speed_of(obs, info), *SPEED_CLIP_MPS))
        if math.hypot(*goal_b) <= self.final_approach_m:  # as the navigator
            speed = approach_speed(goal_b, speed, self.approach_cone_deg)
        yaw = goal_yaw_rate(goal_b, self.gain, 0.6)
        return skill_action(Skill(speed, yaw, self.selector.gait(speed)))


__all__ = [
    "CostToGo",
    "NavigatorConfig",
    "SpeedMapNavigator",
    "StraightToGoal",
    "approach_speed",
    "cost_to_go",
    "goal_yaw_rate",
]
