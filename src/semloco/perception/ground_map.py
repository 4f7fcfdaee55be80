"""From a speed map in the image to speeds on the ground: camera projection and a local map.

`CameraMount` holds the front camera's intrinsics and mounting (a pinhole of vertical field of
view ``fovy_deg`` at ``pos_b_m`` on the trunk, looking along its −z axis, MuJoCo's convention);
`ground_points` casts a pixel's ray from the camera through the trunk's attitude (roll and
pitch from the IMU) onto the level ground ``base_height_m`` below the trunk, giving the point
in the *heading frame* (x forward, y left, level, at the trunk). `LocalSpeedMap` keeps the
speeds of the last frames on a grid in the odometry's frame: each frame's speed-map pixels are
projected with the pose the odometry gives, and the newest frame that saw a cell sets its
speed. Everything here is what a real A1 knows: its camera, its IMU, its odometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from semloco.robot import a1


@dataclass(frozen=True)
class CameraMount:
    """A pinhole camera on the trunk.

    Attributes
    ----------
    pos_b_m : (3,) camera position in the trunk frame (m).
    right_b, up_b : (3,) the image's right and up axes in the trunk frame (unit, orthogonal);
        the camera looks along ``up × right``.
    fovy_deg : vertical field of view (degrees).
    """

    pos_b_m: tuple[float, float, float] = tuple(a1.FRONT_CAMERA_POS_B_M.tolist())
    right_b: tuple[float, float, float] = tuple(a1.FRONT_CAMERA_XYAXES_B[0].tolist())
    up_b: tuple[float, float, float] = tuple(a1.FRONT_CAMERA_XYAXES_B[1].tolist())
    fovy_deg: float = a1.FRONT_CAMERA_FOVY_DEG

    def __post_init__(self):
        if not 1.0 <= self.fovy_deg <= 170.0:
            raise ValueError(f"fovy_deg must be within [1, 170]°, got {self.fovy_deg}")
        r, u = np.asarray(self.right_b, float), np.asarray(self.up_b, float)
        if abs(np.linalg.norm(r) - 1) > 1e-3 or abs(np.linalg.norm(u) - 1) > 1e-3 or abs(r @ u) > 1e-3:
            raise ValueError(f"right_b {self.right_b} and up_b {self.up_b} must be orthonormal")


def attitude_rp(quat_wxyz) -> tuple[float, float]:
    """Roll and pitch (rad, ZYX convention) of a (w, x, y, z) quaternion."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return roll, pitch


def ground_points(
    mount: CameraMount,
    image_size: tuple[int, int],
    u_px: np.ndarray,
    v_px: np.ndarray,
    base_height_m: float,
    roll_rad: float = 0.0,
    pitch_rad: float = 0.0,
    max_range_m: float = 8.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Where pixels (u right, v down, from the top-left corner) see the level ground.

    Returns
    -------
    points : (n, 2) forward and left of the trunk (m), in the heading frame.
    valid : (n,) the ray meets the ground within ``max_range_m`` of the trunk.
    """
    width, height = image_size
    f = 0.5 * height / math.tan(math.radians(mount.fovy_deg) / 2)
    u, v = np.asarray(u_px, float).ravel(), np.asarray(v_px, float).ravel()
    right, up = np.asarray(mount.right_b, float), np.asarray(mount.up_b, float)
    back = np.cross(right, up)  # the camera's +z: it looks along −z
    rays_b = ((u - width / 2) / f)[:, None] * right - ((v - height / 2) / f)[:, None] * up - back
    cr, sr, cp, sp = math.cos(roll_rad), math.sin(roll_rad), math.cos(pitch_rad), math.sin(pitch_rad)
    level_from_b = np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])  # Ry Rx
    rays = rays_b @ level_from_b.T
    origin = level_from_b @ np.asarray(mount.pos_b_m, float) + np.array([0.0, 0.0, base_height_m])
    down = rays[:, 2] < -1e-9
    t = np.where(down, -origin[2] / np.where(down, rays[:, 2], -1.0), 0.0)
    points = origin[:2] + t[:, None] * rays[:, :2]
    valid = down & (np.hypot(points[:, 0], points[:, 1]) <= max_range_m)
    return np.where(valid[:, None], points, 0.0), valid


def speed_map_pixels(image_size: tuple[int, int], map_hw: tuple[int, int], crop_top_frac: float = 0.0):
    """Image pixel centres (u, v) of each cell of an (h, w) speed map over the image with its
    top ``crop_top_frac`` of rows dropped (`semloco.perception.policy.SpeedPolicy`)."""
    width, height = image_size
    h, w = map_hw
    top = round(crop_top_frac * height)
    v = top + (np.arange(h) + 0.5) * (height - top) / h
    u = (np.arange(w) + 0.5) * width / w
    U, V = np.meshgrid(u, v)
    return U, V


@dataclass
class LocalSpeedMap:
    """Speeds seen on the ground over the last frames, on a grid in the odometry's frame.

    Parameters
    ----------
    cell_m : grid spacing (m).
    memory_frames : a cell not seen for this many frames is forgotten.
    """

    cell_m: float = 0.25
    memory_frames: int = 30
    _cells: dict[tuple[int, int], tuple[float, int]] = field(default_factory=dict, repr=False)
    _frame: int = 0

    def __post_init__(self):
        if not (self.cell_m > 0 and self.memory_frames >= 1):
            raise ValueError(
                f"cell_m must be > 0 and memory_frames ≥ 1, got {self.cell_m}, {self.memory_frames}"
            )

    def reset(self) -> None:
        self._cells.clear()
        self._frame = 0

    def add(self, points_xy_m: np.ndarray, speeds_mps: np.ndarray) -> None:
        """Write one frame: the mean speed of its points in each cell (odometry frame)."""
        self._frame += 1
        if len(points_xy_m):
            keys = np.floor(np.asarray(points_xy_m, float) / self.cell_m).astype(np.int64)
            uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
            sums = np.bincount(inverse.ravel(), weights=np.asarray(speeds_mps, float).ravel())
            counts = np.bincount(inverse.ravel())
            for (i, j), s, n in zip(uniq.tolist(), sums, counts, strict=True):
                self._cells[(i, j)] = (float(s / n), self._frame)
        stale = [k for k, (_, seen) in self._cells.items() if self._frame - seen >= self.memory_frames]
        for k in stale:
            del self._cells[k]

    def speed_at(self, x_m: float, y_m: float) -> float | None:
        """The speed last seen at a point, or None where nothing was seen lately."""
        cell = self._cells.get((math.floor(x_m / self.cell_m), math.floor(y_m / self.cell_m)))
        return None if cell is None else cell[0]

    def __len__(self) -> int:
        return len(self._cells)
