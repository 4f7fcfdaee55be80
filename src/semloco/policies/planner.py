"""The privileged field planners: A* over the true field (`FieldPlanner`) and its route at the
learned speed (`PlannerRoute`).

Both read the simulator's truth (the field, the true pose), so they are upper bounds, not robot
policies: `semloco.policies.navigation` has the policies a robot can run.

`FieldPlanner` walks each class at its catalogue ``max_safe_speed_mps`` unless told other
speeds (``speeds_mps``). `class_speeds_from_sweep` reads them from a safe-speed sweep
(``semloco bench sweep --json``): per class, the safe speed that made the fastest progress.
In vegetation that is not the fastest safe one: the layer drag holds a fast foot longer, and
on the third calibration round's grass 0.75 m/s made 0.70 m/s of progress where 1.0 m/s made
0.48 (`docs/results/history/sweep_round3`). Named ``field-planner:SWEEP_JSON`` in `make_policy`.
"""

from __future__ import annotations

import heapq
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS, GaitSelector, Skill
from semloco.policies.skills import SkillPolicy, model_image_size, skill_action

EDGE_PACE_S_PER_M = 4.0 / SPEED_CLIP_MPS[0]
"""The planner's pace within its clearance of the field's edge: four times the slowest
skill's, so it walks there only where no other way is."""


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


@dataclass
class FieldPlanner(SkillPolicy):
    """Privileged: A* over the true field, every cell's cost its length over its class's
    speed; follows the path by the true pose at the speed of the class ``lookahead_m`` ahead
    on it. A class's speed is ``speeds_mps[name]`` where given, else its catalogue
    ``max_safe_speed_mps``."""

    resolution_m: float = 0.5
    lookahead_m: float = 1.0
    gain: float = 1.5
    speeds_mps: Mapping[str, float] = field(default_factory=dict)
    needs_image: ClassVar[bool] = False
    privileged: ClassVar[bool] = True
    kind: ClassVar[str] = "field-planner"
    path_xy_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)

    def reset(self, env) -> None:
        base = env.unwrapped
        self._field, self._catalogue = base.task.field, base.world.catalogue
        start = (float(base.robot.data.qpos[0]), float(base.robot.data.qpos[1]))
        self.path_xy_m = plan_fastest_path(
            self._field, self._catalogue, start, self._field.goal_xy_m, self.resolution_m,
            speeds_mps=self.speeds_mps,
        )  # fmt: skip
        self._index, self._speed = 0, float(SPEED_CLIP_MPS[0])

    def speed_of(self, obs, info):
        return self._speed

    def __call__(self, obs, info):
        if len(self.path_xy_m) == 0:
            raise RuntimeError("FieldPlanner.reset(env) must be called after env.reset")
        xy = np.array([info["x_m"], info["y_m"]])
        path = self.path_xy_m
        ahead = path[self._index :]
        self._index += int(np.argmin(np.hypot(*(ahead - xy).T)))
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[self._index :], axis=0).T))])
        target = path[self._index + int(np.searchsorted(along, self.lookahead_m).clip(0, len(along) - 1))]
        error = _wrap(math.atan2(target[1] - xy[1], target[0] - xy[0]) - float(info["heading_rad"]))
        yaw = float(np.clip(self.gain * error, -0.6, 0.6))
        self._speed = float(np.clip(self._route_speed(obs, target), *SPEED_CLIP_MPS))
        return skill_action(Skill(self._speed, yaw, self.selector.gait(self._speed)))

    def _route_speed(self, obs, target) -> float:
        """The speed towards ``target`` (a point of the path): the true class's."""
        name = self._field.terrain_at(float(target[0]), float(target[1]))
        return class_speed_mps(self._catalogue, name, self.speeds_mps)


class PlannerRoute(FieldPlanner):
    """Privileged route, learned speed: `FieldPlanner`'s path (A* over the true field), walked
    at the camera speed policy's speed. It parts the planner's lead into route and speed: a
    navigator that matches it chose as good a way as the planner, at the speeds it knows.

    Parameters
    ----------
    name : the policy's name in results.
    speed_fn : ``image -> speed_mps`` (a `semloco.perception.policy.SpeedPolicy`).
    """

    needs_image: ClassVar[bool] = True
    kind: ClassVar[str] = "planner-route"

    def __init__(self, name: str, speed_fn, selector: GaitSelector | None = None):
        super().__init__(name, selector or GaitSelector())
        self.speed_fn = speed_fn

    @property
    def image_size(self) -> tuple[int, int]:
        return model_image_size(self.speed_fn)

    def _route_speed(self, obs, target) -> float:
        return float(self.speed_fn(obs["image"]))


def widened_pace(pace: np.ndarray, cells: int, outside_pace: float | None = None) -> np.ndarray:
    """Each node's slowest pace within ``cells`` nodes (a square): the robot's body and feet
    reach beyond its centre, so a path along a slow class keeps clear of it. Beyond the grid
    the pace is ``outside_pace`` (None: the edge node's own, so the edge is no obstacle)."""
    if cells <= 0:
        return pace
    if outside_pace is None:
        padded = np.pad(pace, cells, mode="edge")
    else:
        padded = np.pad(pace, cells, mode="constant", constant_values=float(outside_pace))
    ny, nx = pace.shape
    shifts = range(2 * cells + 1)
    return np.max([padded[a : a + ny, b : b + nx] for a in shifts for b in shifts], axis=0)


def class_speed_mps(catalogue, name: str, speeds_mps: Mapping[str, float] | None = None) -> float:
    """A class's speed for the planner: ``speeds_mps[name]``, else its ``max_safe_speed_mps``."""
    speeds_mps = speeds_mps or {}
    return float(speeds_mps[name] if name in speeds_mps else catalogue[name].max_safe_speed_mps)


def class_speeds_from_sweep(path: str | Path) -> dict[str, float]:
    """Per class of a safe-speed sweep report (``semloco bench sweep --json``, or its
    ``sweep.json``): the speed, among those every trial crossed, whose trials made the most
    progress per second (course metres over time; ties go to the slower).

    Raises
    ------
    ValueError
        For a file that is not a sweep report (no ``runs`` with ``terrain``, ``speed_mps``,
        ``success``, ``x_m`` and ``time_s``), or a class no speed of which every trial crossed.
    """
    path = Path(path)
    try:
        runs = json.loads(path.read_text())["runs"]
        rows = [
            (r["terrain"], float(r["speed_mps"]), bool(r["success"]), float(r["x_m"]) / float(r["time_s"]))
            for r in runs
        ]
    except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError) as err:
        raise ValueError(f"{path}: not a safe-speed sweep report ({type(err).__name__}: {err})") from None
    by_cell: dict[tuple[str, float], list[tuple[bool, float]]] = {}
    for terrain, speed, success, rate in rows:
        by_cell.setdefault((terrain, speed), []).append((success, rate))
    speeds: dict[str, float] = {}
    for terrain in sorted({t for t, _ in by_cell}):
        safe = {
            s: float(np.mean([r for _, r in cell]))
            for (t, s), cell in by_cell.items()
            if t == terrain and all(ok for ok, _ in cell)
        }
        if not safe:
            raise ValueError(f"{path}: no speed of class {terrain!r} was crossed in every trial")
        speeds[terrain] = max(sorted(safe), key=lambda s: safe[s])
    return speeds


def plan_fastest_path(
    field,
    catalogue,
    start_xy_m,
    goal_xy_m,
    resolution_m: float = 0.5,
    clearance_m: float = 0.75,
    speeds_mps: Mapping[str, float] | None = None,
) -> np.ndarray:
    """A* on a ``resolution_m`` grid over the field (8 neighbours): the path ``(n, 2)`` (m) of
    least time when every class is walked at its speed (`class_speed_mps`), the centre kept
    ``clearance_m`` from slower classes and from the field's edge where it can be
    (`widened_pace`)."""
    sx, sy = field.size_m
    nx, ny = round(sx / resolution_m), round(sy / resolution_m)
    xs, ys = (np.arange(nx) + 0.5) * resolution_m, (np.arange(ny) + 0.5) * resolution_m
    X, Y = np.meshgrid(xs, ys)
    j, i = field.cell_of(X, Y)
    names = np.array(field.cells)[j, i]
    speed = np.vectorize(lambda name: class_speed_mps(catalogue, name, speeds_mps))(names)
    # s per m; the field's edge counts as the slowest ground: a path along it keeps clear of it,
    # or the trunk's sway walks it off the field
    pace = widened_pace(
        1.0 / np.clip(speed, *SPEED_CLIP_MPS),
        round(clearance_m / resolution_m),
        outside_pace=EDGE_PACE_S_PER_M,
    )
    fastest = float(pace.min())

    def node(x: float, y: float) -> tuple[int, int]:
        return min(max(int(y / resolution_m), 0), ny - 1), min(max(int(x / resolution_m), 0), nx - 1)

    start, goal = node(*start_xy_m), node(*goal_xy_m)
    best = {start: 0.0}
    came: dict[tuple[int, int], tuple[int, int]] = {}
    frontier = [(0.0, start)]
    steps = [(dj, di) for dj in (-1, 0, 1) for di in (-1, 0, 1) if dj or di]
    while frontier:
        _, here = heapq.heappop(frontier)
        if here == goal:
            break
        for dj, di in steps:
            there = (here[0] + dj, here[1] + di)
            if not (0 <= there[0] < ny and 0 <= there[1] < nx):
                continue
            length = resolution_m * math.hypot(dj, di)
            cost = best[here] + 0.5 * length * (pace[here] + pace[there])
            if cost < best.get(there, math.inf):
                best[there], came[there] = cost, here
                remaining = resolution_m * math.hypot(goal[0] - there[0], goal[1] - there[1]) * fastest
                heapq.heappush(frontier, (cost + remaining, there))
    cells = [goal]
    while cells[-1] != start:
        cells.append(came[cells[-1]])
    cells.reverse()
    path = [(xs[i], ys[j]) for j, i in cells]
    return np.array([start_xy_m, *path[1:-1], goal_xy_m], float)
