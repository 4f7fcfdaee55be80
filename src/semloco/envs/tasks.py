"""Tasks: what an episode asks of the robot, on any backend (`semloco.envs.env.SemlocoEnv`).

A task says where an episode starts, what counts as progress (the reward), when the robot
has left the course, what ends the episode, where the operator puts a failed robot back and
what it tells the robot then, the observations beyond image and proprioception, and the info
keys of its own. It reads positions the backend gives (the simulator's truth, or a robot's
odometry) and never the backend's internals, so one task runs in simulation and on a robot.

=============  ========================================  ========================================
               `TrailTask`                               `FieldTask`
=============  ========================================  ========================================
start          ``x_m`` on the centre line, facing +x     the field's start pose
progress       metres gained along +x                    metres the distance to the goal shrank
course         ``|y|`` within the trail less 0.25 m      0.25 m inside the field's edge
end            truncated 1 m before the trail's end      terminated within ``goal_radius_m``
stuck          gained along +x                           moved (any direction)
put back       where it failed, on the centre line,      where it failed, 1 m inside the edge,
               facing along the trail; told the trail's  facing the goal; told that pose
               line and direction, x from its estimate
looks ahead    1 m along the trail                       1 m along its heading
=============  ========================================  ========================================
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from gymnasium import spaces

from semloco.envs.judge import Pose
from semloco.robot.geometry import quat_yaw_rad
from semloco.robot.types import PrivilegedState
from semloco.terrain.field import FieldSpec
from semloco.terrain.trail import TrailSpec

LOOK_AHEAD_M = 1.0
"""How far ahead ``terrain_ahead`` looks (where the speed policy looks)."""

COURSE_MARGIN_M = 0.25
"""The trunk this close to the trail's side or the field's edge has left the course."""

TRAIL_END_MARGIN_M = 1.0
"""A trail episode is truncated this far before the trail's end (the robot has arrived)."""

PUT_BACK_MARGIN_M = 1.0
"""A robot is put back at least this far inside a field, and within this much of a trail's end."""

SLOWEST_TIMED_MPS = 0.25
"""The default time limit lets a robot cover the course at this speed, plus `EXTRA_TIME_S`."""
EXTRA_TIME_S = 30.0


class TrailTask:
    """Walk a trail to its end, along +x from the start (see the module docstring).

    Parameters
    ----------
    trail : the trail; None on a robot with no trail described (the episode then ends only
        on a failure or the time limit).
    width_m : the trail's width (the course is ``|y| ≤ width_m / 2 − COURSE_MARGIN_M``).
    start_x_m : where `reset` stands the robot unless ``options["x_m"]`` says otherwise.
    """

    name: ClassVar[str] = "trail"
    privileged_info_keys: ClassVar[tuple[str, ...]] = ("distance_m",)
    stuck_verb: ClassVar[str] = "gained"
    off_course_kind: ClassVar[str] = "off_trail"
    records_y: ClassVar[bool] = False

    def __init__(self, trail: TrailSpec | None, width_m: float = 4.0, start_x_m: float = 0.0):
        self.trail, self.width_m, self.start_x_m = trail, float(width_m), float(start_x_m)

    def observation_spaces(self) -> dict[str, spaces.Space]:
        return {}

    def start_pose(self, options: dict) -> Pose:
        x = float(options.get("x_m", self.start_x_m))
        if self.trail is not None and not 0.0 <= x < self.trail.length_m - TRAIL_END_MARGIN_M:
            end = self.trail.length_m - TRAIL_END_MARGIN_M
            raise ValueError(f"start x_m={x} outside the trail (0 … {end:.1f} m)")
        return Pose(x, 0.0, 0.0)

    def default_max_episode_s(self) -> float:
        """The trail at `SLOWEST_TIMED_MPS`, plus `EXTRA_TIME_S`; 600 s without a trail."""
        if self.trail is None:
            return 600.0
        return self.trail.length_m / SLOWEST_TIMED_MPS + EXTRA_TIME_S

    @staticmethod
    def made_good(xy0: tuple[float, float], xy: tuple[float, float]) -> float:
        """Metres gained along the trail (+x)."""
        return xy[0] - xy0[0]

    def step_terms(self, start_xy, last_xy, xy) -> tuple[float, float]:
        """(progress, distance walked) of one step: both the metres gained along +x since the
        last step's end (or the put-back)."""
        gained = xy[0] - last_xy[0]
        return gained, gained

    def off_course(self, xy) -> str | None:
        y = xy[1]
        if self.trail is not None and abs(y) > self.width_m / 2 - COURSE_MARGIN_M:
            return f"left the trail sideways (y = {y:.2f} m)"
        return None

    def reached(self, xy) -> bool:
        return False

    def at_end(self, xy) -> bool:
        return self.trail is not None and xy[0] >= self.trail.length_m - TRAIL_END_MARGIN_M

    def look_points(self, xy, heading_rad: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Where ``terrain`` and ``terrain_ahead`` are read: under the trunk, 1 m along the trail."""
        return (xy[0], xy[1]), (xy[0] + LOOK_AHEAD_M, xy[1])

    def put_back_pose(self, xy) -> Pose:
        """Where it failed (kept off the trail's ends), on the centre line, facing along."""
        length = self.trail.length_m
        x = min(max(float(xy[0]), 0.5), length - (TRAIL_END_MARGIN_M + 0.5))
        return Pose(x, 0.0, 0.0)

    def odometry_after_put_back(
        self, pose: Pose, placed_yaw_rad: float, settled: PrivilegedState, odom_xy
    ) -> tuple[float, float, float]:
        """The operator tells the robot where the trail is: ``(x0, y0, IMU yaw of heading 0)``.

        The lateral odometry and the heading restart from the trail's centre line and
        direction, the distance walked goes on. Settling on stones turns the robot by up to
        ~3°; counting heading 0 from the settled pose instead walked it off the trail at 2-6 cm
        per metre.
        """
        trail_yaw_on_imu = placed_yaw_rad - quat_yaw_rad(settled.base_quat_wxyz)
        return float(odom_xy[0]), float(settled.base_pos_m[1]), trail_yaw_on_imu

    def observe(self, odom: dict) -> dict[str, np.ndarray]:
        return {}

    def info(self, xy, heading_rad: float, start: Pose, walked_m: float, failed: bool) -> dict:
        return {"distance_m": round(round(xy[0], 9) - start.x_m, 9)}


class FieldTask:
    """Reach a field's goal (see the module docstring).

    Parameters
    ----------
    field : the field: start pose, goal, its radius, and (in simulation) the ground.
    start_margin_m : how far inside the field a start given in ``options`` must lie
        (`PUT_BACK_MARGIN_M` in simulation; 0 on a robot, where the operator stood it).
    """

    name: ClassVar[str] = "field"
    privileged_info_keys: ClassVar[tuple[str, ...]] = (
        "heading_rad", "distance_to_goal_m", "goal_reached", "path_length_m",
    )  # fmt: skip
    stuck_verb: ClassVar[str] = "moved"
    off_course_kind: ClassVar[str] = "off_field"
    records_y: ClassVar[bool] = True

    def __init__(self, field: FieldSpec, start_margin_m: float = PUT_BACK_MARGIN_M):
        self.field, self.start_margin_m = field, float(start_margin_m)

    def observation_spaces(self) -> dict[str, spaces.Space]:
        """``goal``: the goal in the body frame from odometry, (ahead, left) metres."""
        return {"goal": spaces.Box(-np.inf, np.inf, (2,), np.float32)}

    def start_pose(self, options: dict) -> Pose:
        x = float(options.get("x_m", self.field.start_xy_m[0]))
        y = float(options.get("y_m", self.field.start_xy_m[1]))
        heading = float(options.get("heading_rad", self.field.start_heading_rad))
        if not (bool(self.field.contains(x, y, self.start_margin_m)) and math.isfinite(heading)):
            inside = f"lie {self.start_margin_m} m inside" if self.start_margin_m else "lie on"
            raise ValueError(
                f"start ({x}, {y}) must {inside} field {self.field.name!r} (size {self.field.size_m} m), "
                "with a finite heading"
            )
        return Pose(x, y, heading)

    def default_max_episode_s(self) -> float:
        """Twice the straight distance to the goal at `SLOWEST_TIMED_MPS`, plus `EXTRA_TIME_S`."""
        straight = math.dist(self.field.start_xy_m, self.field.goal_xy_m)
        return 2.0 * straight / SLOWEST_TIMED_MPS + EXTRA_TIME_S

    @staticmethod
    def made_good(xy0: tuple[float, float], xy: tuple[float, float]) -> float:
        """Metres moved, in any direction."""
        return math.dist(xy, xy0)

    def goal_distance_m(self, xy) -> float:
        return math.dist((float(xy[0]), float(xy[1])), self.field.goal_xy_m)

    def step_terms(self, start_xy, last_xy, xy) -> tuple[float, float]:
        """(progress, distance walked): how much nearer the goal than at the step's start, and
        the length of the step from the last step's end (or the put-back)."""
        walked = float(np.hypot(*(np.asarray(xy) - np.asarray(last_xy))))
        return self.goal_distance_m(start_xy) - self.goal_distance_m(xy), walked

    def off_course(self, xy) -> str | None:
        x, y = xy
        if not bool(self.field.contains(x, y, COURSE_MARGIN_M)):
            return f"walked off the field at ({x:.2f}, {y:.2f}) m"
        return None

    def reached(self, xy) -> bool:
        return self.goal_distance_m(xy) <= self.field.goal_radius_m

    def at_end(self, xy) -> bool:
        return False

    def look_points(self, xy, heading_rad: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Under the trunk and 1 m along its heading."""
        x, y = xy
        return (x, y), (x + LOOK_AHEAD_M * math.cos(heading_rad), y + LOOK_AHEAD_M * math.sin(heading_rad))

    def put_back_pose(self, xy) -> Pose:
        """Where it failed, `PUT_BACK_MARGIN_M` inside the field, facing the goal."""
        sx, sy = self.field.size_m
        m = PUT_BACK_MARGIN_M
        x = min(max(float(xy[0]), m), sx - m)
        y = min(max(float(xy[1]), m), sy - m)
        gx, gy = self.field.goal_xy_m
        return Pose(x, y, math.atan2(gy - y, gx - x))

    def odometry_after_put_back(
        self, pose: Pose, placed_yaw_rad: float, settled: PrivilegedState, odom_xy
    ) -> tuple[float, float, float]:
        """The operator tells the robot the pose it was put back in."""
        return pose.x_m, pose.y_m, placed_yaw_rad - pose.heading_rad

    def observe(self, odom: dict) -> dict[str, np.ndarray]:
        """The ``goal`` observation: the goal seen from the odometry's pose."""
        return {"goal": goal_in_body_frame(self.field.goal_xy_m, odom)}

    def info(self, xy, heading_rad: float, start: Pose, walked_m: float, failed: bool) -> dict:
        distance = self.goal_distance_m(xy)
        return {
            "heading_rad": round(heading_rad, 9),
            "distance_to_goal_m": round(distance, 9),
            "goal_reached": not failed and distance <= self.field.goal_radius_m,
            "path_length_m": round(walked_m, 9),
        }


def goal_in_body_frame(goal_xy_m, odom: dict) -> np.ndarray:
    """``goal_xy_m`` (field frame) seen from the odometry's pose (``odom_x_m``, ``odom_y_m``,
    ``odom_heading_rad``), as (ahead, left) float32 metres."""
    dx = goal_xy_m[0] - odom["odom_x_m"]
    dy = goal_xy_m[1] - odom["odom_y_m"]
    c, s = math.cos(odom["odom_heading_rad"]), math.sin(odom["odom_heading_rad"])
    return np.array([c * dx + s * dy, -s * dx + c * dy], np.float32)


Task = TrailTask | FieldTask
