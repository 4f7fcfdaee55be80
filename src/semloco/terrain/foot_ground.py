"""`FootGround`: each foot stands on the continuous ground surface, not on the height field's prisms.

MuJoCo collides a geom with a height field one triangular prism at a time. Where a 2 cm foot
sphere sinks about its radius into a steep cell, the nearest way out of a single prism is
through its vertical side wall, although the neighbouring prism closes that way: contacts
with horizontal normals on both sides then squeeze the foot with hundreds of newtons and hold
it while the leg is meant to swing (`semloco.bench.wedges` counts these). Real stones have no
such walls inside them.

With ``WorldConfig(foot_contact="surface")`` every foot collides with a plate of its own
instead: a box whose top face is the tangent plane of the ground's continuous height function
(`semloco.terrain.heights.TerrainHeights`, the function the height field samples) at the
point where the foot would touch it; with ``"sampled"`` the plane is that of the height
field's own surface (the samples bilinearly interpolated: the stones' peaks cut as the field
cuts them, so feet meet the ground the trunk, the legs and the camera meet), re-placed before every physics substep with the grip
of the tile under the foot. A foot therefore meets the surface the terrain
describes, with the normal of its slope: a swing foot driven into a stone's face is pushed up
and back by that face (it trips, as on real ground), and it is never held by a wall that is
not there. The trunk, hips, thighs and calves still collide with the height field, so falls
and shin strikes stay as they were. The plates sit in geom group `PLATE_GROUP`, which no
camera draws, and are transparent.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import mujoco
import numpy as np

from semloco.jit import kernel
from semloco.robot import a1
from semloco.robot.a1 import GROUND_PRIORITY
from semloco.terrain.drag import FOOT_RADIUS_M

FOOT_CONTACT_MODES = ("hfield", "surface", "sampled")
"""``hfield``: feet collide with the height field's prisms (MuJoCo's own); ``surface``: with
their `FootGround` plates on the continuous ground; ``sampled``: with plates on the height
field's own surface (its samples, interpolated), the shape the rest of the robot and the
camera meet, without the prisms' inner walls."""

PLATE_MODES = ("surface", "sampled")
"""The modes in which the feet stand on `FootGround` plates."""

PLATE_GROUP = 5
"""Geom group of the plates: MuJoCo's renderer draws groups 0 to 2 by default, so cameras skip them."""

PLATE_HALF_SIZE_M = (0.12, 0.12, 0.05)
"""Half extents of a plate (box): wider than a foot moves in one substep, thick enough that a
foot pressed hard into it is still above its bottom."""

SLOPE_STEP_M = 0.003
"""Step of the finite differences that give the surface's slope under a foot."""

TILE_BIT = 2
"""Collision bit (contype/conaffinity) of the height-field tiles and of the robot's non-foot geoms."""

ROBOT_BIT = 1
"""Collision bit the robot's geoms share with each other (feet included), as in the shipped model."""


def plate_bit(leg: int) -> int:
    """The collision bit that pairs foot ``leg`` with its own plate only."""
    return 1 << (2 + leg)


def add_plates(spec: mujoco.MjSpec, friction: float, solref, solimp) -> None:
    """Add one mocap plate per foot to ``spec`` and re-wire collisions so that feet touch only
    their plates (and the robot), and the rest of the robot the height-field tiles.

    The tiles must already carry `TILE_BIT` (`semloco.terrain.world.TiledWorld` gives it them);
    the plates get the tiles' contact softness (``solref``, ``solimp``) and start with grip ``friction``.
    """
    robot_bodies = _robot_body_names(spec)
    feet = {f"{leg}_foot": i for i, leg in enumerate(a1.LEG_NAMES)}
    for geom in spec.geoms:
        body = geom.parent.name
        if body not in robot_bodies or (geom.contype == 0 and geom.conaffinity == 0):
            continue  # not the robot's, or visual only
        if body in feet:
            geom.contype = ROBOT_BIT
            geom.conaffinity = ROBOT_BIT | plate_bit(feet[body])
        else:
            geom.contype = ROBOT_BIT | TILE_BIT
            geom.conaffinity = ROBOT_BIT | TILE_BIT
    for i, leg in enumerate(a1.LEG_NAMES):
        body = spec.worldbody.add_body(name=f"{leg}_ground", mocap=True, pos=[0.0, 0.0, -10.0])
        body.add_geom(
            name=f"{leg}_ground",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(PLATE_HALF_SIZE_M),
            pos=[0.0, 0.0, -PLATE_HALF_SIZE_M[2]],  # top face through the body's origin
            contype=plate_bit(i),
            conaffinity=0,
            priority=GROUND_PRIORITY,  # the tile's friction, not the foot's
            friction=[friction, 0.02, 0.01],
            solref=list(solref),
            solimp=list(solimp),
            group=PLATE_GROUP,
            rgba=[0.0, 0.0, 0.0, 0.0],
        )


def _robot_body_names(spec: mujoco.MjSpec) -> set[str]:
    trunk = spec.body(a1.TRUNK_BODY)
    names, stack = set(), [trunk]
    while stack:
        body = stack.pop()
        names.add(body.name)
        stack.extend(body.bodies)
    return names


class Ground(Protocol):
    """What the plates are laid on: the ground's height (continuous and as sampled) and grip at points (x, y)."""

    def ground_height(self, x_m, y_m) -> np.ndarray: ...

    def sampled_height(self, x_m, y_m) -> np.ndarray: ...

    def grip_at(self, x_m, y_m) -> np.ndarray: ...


class SampleGrid(NamedTuple):
    """The height field's samples under the window, for the ``"sampled"`` plates' kernel.

    ``heights_m`` (rows along y, columns along x) holds the window's tiles side by side (a
    shared edge once); sample (j, i) lies at ``(x0_m + i · dx_m, y0_m + j · dy_m)``;
    ``grip`` is each tile's sliding friction, ``tile_columns`` the sample steps a tile spans.
    """

    heights_m: np.ndarray
    x0_m: float
    dx_m: float
    y0_m: float
    dy_m: float
    grip: np.ndarray
    tile_columns: int


class FootGround:
    """Lays each foot's plate on the tangent plane of the ground where it would touch, before a substep.

    Parameters
    ----------
    ground : the terrain world (its height functions and tile grip).
    model : the world's MuJoCo model, built with a plate mode (`PLATE_MODES`).
    mode : ``"surface"`` (the continuous ground) or ``"sampled"`` (the height field's surface).
    """

    def __init__(self, ground: Ground, model: mujoco.MjModel, mode: str = "surface"):
        if mode not in PLATE_MODES:
            raise ValueError(f"plate mode must be one of {PLATE_MODES}, got {mode!r}")
        self.ground = ground
        self._height = ground.sampled_height if mode == "sampled" else ground.ground_height
        self.feet = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in a1.FOOT_BODIES])
        bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_ground") for leg in a1.LEG_NAMES]
        if min(bodies) < 0:
            raise ValueError(f"the model has no foot plates: build the world with foot_contact in {PLATE_MODES}")
        self.mocap = np.array([model.body_mocapid[b] for b in bodies])
        self.plates = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_ground") for leg in a1.LEG_NAMES]
        )
        self._offsets = np.array([[0.0, 0.0], [SLOPE_STEP_M, 0.0], [0.0, SLOPE_STEP_M]])
        self.mode = mode
        self._grid: tuple | None = None  # a `SampleGrid` as a plain tuple (`semloco.jit`)

    def set_samples(self, grid: SampleGrid) -> None:
        """The window's height-field samples (the ``"sampled"`` mode's ground; the world
        hands them over whenever its window moves)."""
        self._grid = (
            np.ascontiguousarray(grid.heights_m, float), float(grid.x0_m), float(grid.dx_m),
            float(grid.y0_m), float(grid.dy_m), np.ascontiguousarray(grid.grip, float),
            int(grid.tile_columns),
        )  # fmt: skip

    def place(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Put every plate under its foot now: the tangent plane and grip of the ground at the
        point the foot sphere would touch (its centre less a radius along the normal there)."""
        if self.mode == "sampled":
            if self._grid is None:
                raise RuntimeError("sampled plates need the window's samples (FootGround.set_samples)")
            _place_on_samples(
                data.xpos, self.feet, data.mocap_pos, data.mocap_quat, self.mocap,
                model.geom_friction, self.plates, self._grid,
            )  # fmt: skip
            return
        centre = data.xpos[self.feet, :2]
        _, normal = self._surface(centre)
        # one fixed-point step from the point below the centre to the touching point: exact on
        # a plane, and on a stone's face it is the face the foot meets, not the ground beside it
        touch = centre - FOOT_RADIUS_M * normal[:, :2]
        h, normal = self._surface(touch)
        data.mocap_pos[self.mocap, 0] = touch[:, 0]
        data.mocap_pos[self.mocap, 1] = touch[:, 1]
        data.mocap_pos[self.mocap, 2] = h
        # the quaternion turning z onto the unit normal n is ∝ (1 + n_z, −n_y, n_x, 0)
        nx, ny, nz = normal.T
        quat = np.stack([1.0 + nz, -ny, nx, np.zeros_like(nz)], axis=1)
        data.mocap_quat[self.mocap] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        model.geom_friction[self.plates, 0] = self.ground.grip_at(touch[:, 0], touch[:, 1])

    def _surface(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ground height at the points ``xy`` (n, 2) and the unit normals there (n, 3)."""
        pts = xy[:, None, :] + self._offsets[None, :, :]  # (n, here / +x / +y, 2)
        h = self._height(pts[..., 0], pts[..., 1])
        dhdx = (h[:, 1] - h[:, 0]) / SLOPE_STEP_M
        dhdy = (h[:, 2] - h[:, 0]) / SLOPE_STEP_M
        normal = np.stack([-dhdx, -dhdy, np.ones_like(dhdx)], axis=1)
        return h[:, 0], normal / np.linalg.norm(normal, axis=1, keepdims=True)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.place(model, data)


@kernel
def _sample_plane(grid, x: float, y: float) -> tuple[float, float, float, float]:
    """Height and unit normal (h, nx, ny, nz) of the samples' bilinear surface at (x, y)."""
    grid = SampleGrid(*grid)
    Z = grid.heights_m
    rows, cols = Z.shape
    u = min(max((x - grid.x0_m) / grid.dx_m, 0.0), cols - 1.000001)
    v = min(max((y - grid.y0_m) / grid.dy_m, 0.0), rows - 1.000001)
    i, j = int(math.floor(u)), int(math.floor(v))
    fu, fv = u - i, v - j
    h00, h10, h01, h11 = Z[j, i], Z[j, i + 1], Z[j + 1, i], Z[j + 1, i + 1]
    h = (1.0 - fv) * ((1.0 - fu) * h00 + fu * h10) + fv * ((1.0 - fu) * h01 + fu * h11)
    dhdx = ((1.0 - fv) * (h10 - h00) + fv * (h11 - h01)) / grid.dx_m
    dhdy = ((1.0 - fu) * (h01 - h00) + fu * (h11 - h10)) / grid.dy_m
    norm = math.sqrt(dhdx * dhdx + dhdy * dhdy + 1.0)
    return h, -dhdx / norm, -dhdy / norm, 1.0 / norm


@kernel
def _place_on_samples(xpos, feet, mocap_pos, mocap_quat, mocap, friction, plates, grid) -> None:
    """`FootGround.place` on the height field's samples (`SampleGrid`, as a plain tuple), in place."""
    samples = SampleGrid(*grid)
    tiles = samples.grip.shape[0]
    for leg in range(feet.shape[0]):
        cx, cy = xpos[feet[leg], 0], xpos[feet[leg], 1]
        _, nx, ny, _ = _sample_plane(grid, cx, cy)
        # one fixed-point step from below the centre to the touching point (as `place`)
        tx, ty = cx - FOOT_RADIUS_M * nx, cy - FOOT_RADIUS_M * ny
        h, nx, ny, nz = _sample_plane(grid, tx, ty)
        k = mocap[leg]
        mocap_pos[k, 0], mocap_pos[k, 1], mocap_pos[k, 2] = tx, ty, h
        # the quaternion turning z onto the unit normal n is ∝ (1 + n_z, −n_y, n_x, 0)
        qn = math.sqrt((1.0 + nz) ** 2 + ny * ny + nx * nx)
        mocap_quat[k, 0], mocap_quat[k, 1] = (1.0 + nz) / qn, -ny / qn
        mocap_quat[k, 2], mocap_quat[k, 3] = nx / qn, 0.0
        step = (tx - samples.x0_m) / (samples.dx_m * samples.tile_columns)
        tile = min(max(int(math.floor(step)), 0), tiles - 1)
        friction[plates[leg], 0] = samples.grip[tile]
