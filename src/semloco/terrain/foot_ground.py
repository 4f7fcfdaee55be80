"""`FootGround`: each foot stands on the continuous ground surface, not on the height field's prisms.

MuJoCo collides a geom with a height field one triangular prism at a time. Where a 2 cm foot
sphere sinks about its radius into a steep cell, the nearest way out of a single prism is
through its vertical side wall, although the neighbouring prism closes that way: contacts
with horizontal normals on both sides then squeeze the foot with hundreds of newtons and hold
it while the leg is meant to swing (`semloco.bench.wedges` counts these). Real stones have no
such walls inside them.

With ``WorldConfig(foot_contact="surface")`` on a trail (the default there) or
``FieldWorldConfig(foot_contact="surface")`` on a field, every foot collides with a plate of
its own instead: a box whose top face is the tangent plane of the ground's continuous height
function (`semloco.terrain.heights.TerrainHeights` on a trail,
`semloco.terrain.field_heights.FieldHeights` on a field: the function the height field
samples) at the
point where the foot would touch it, re-placed before every physics substep with the grip
of the tile under the foot. A foot therefore meets the surface the terrain
describes, with the normal of its slope: a swing foot driven into a stone's face is pushed up
and back by that face (it trips, as on real ground), and it is never held by a wall that is
not there. The trunk, hips, thighs and calves still collide with the height field, so falls
and shin strikes stay as they were. The plates sit in geom group `PLATE_GROUP`, which no
camera draws, and are transparent.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from semloco.jit import kernel
from semloco.robot import a1
from semloco.robot.a1 import GROUND_PRIORITY
from semloco.terrain.drag import FOOT_RADIUS_M
from semloco.terrain.surface_kernel import FieldTables, HeightTables, field_height_at, height_at

FOOT_CONTACT_MODES = ("hfield", "surface")
"""``hfield``: feet collide with the height field's prisms (MuJoCo's own); ``surface``: with
their `FootGround` plates on the continuous ground."""

DEFAULT_FOOT_CONTACT = "surface"
"""What a trail's feet stand on unless told: their plates. On the height field's prisms a foot
is wedged and held (hundreds to thousands of newtons, horizontal normals) about 6 times per
100 m of rock at 0.5 m/s, a ground that cannot exist (docs/failures.md)."""

DEFAULT_FIELD_FOOT_CONTACT = "hfield"
"""What a field's feet stand on unless told: the height field, on which the stored field
results were walked (plates move them)."""


def contact_tag(foot_contact: str) -> str:
    """What stored-run keys add to a trail's physics digest for the feet's contact: nothing for
    the height field (runs stored before plates existed keep their keys), ``"+surface"`` for plates."""
    if foot_contact not in FOOT_CONTACT_MODES:
        raise ValueError(f"foot_contact must be one of {FOOT_CONTACT_MODES}, got {foot_contact!r}")
    return "" if foot_contact == "hfield" else f"+{foot_contact}"


PLATE_GROUP = 5
"""Geom group of the plates: MuJoCo's renderer draws groups 0 to 2 by default, so cameras skip them."""

PLATE_HALF_SIZE_M = (0.12, 0.12, 0.05)
"""Half extents of a plate (box): wider than a foot moves in one substep, thick enough that a
foot pressed hard into it is still above its bottom."""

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


class GripGrid(NamedTuple):
    """The grip of the tiles under a world's window, for the plates' kernel: tile (r, c) of
    ``grip`` (rows along y, columns along x) spans ``x0_m + [c, c + 1) · tile_m`` and ``y0_m +
    [r, r + 1) · tile_m``; points beyond the grid take its nearest edge tile's, so a trail's
    one row of tiles holds at every y."""

    x0_m: float
    y0_m: float
    tile_m: float
    grip: np.ndarray


class FootGround:
    """Lays each foot's plate on the tangent plane of the ground where it would touch, before a substep.

    Parameters
    ----------
    tables : the ground's height function: a trail's (`HeightTables`, from
        `semloco.terrain.heights.TerrainHeights.tables`) or a field's (`FieldTables`, from
        `semloco.terrain.field_heights.FieldHeights.tables`), evaluated with its exact slope by
        its compiled kernel (`semloco.terrain.surface_kernel`).
    model : the world's MuJoCo model, built with ``foot_contact="surface"``.

    The world hands over the grip of the tiles under its window (`set_grip`) whenever the
    window moves.
    """

    def __init__(self, tables: HeightTables | FieldTables, model: mujoco.MjModel):
        place = _PLACERS.get(type(tables))
        if place is None:
            raise TypeError(f"FootGround needs HeightTables or FieldTables, got {type(tables).__name__}")
        self._place_plates = place  # the kernel of this kind of ground, chosen once
        self.feet = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in a1.FOOT_BODIES])
        bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_ground") for leg in a1.LEG_NAMES]
        if min(bodies) < 0:
            raise ValueError("the model has no foot plates: build the world with foot_contact='surface'")
        self.mocap = np.array([model.body_mocapid[b] for b in bodies])
        self.plates = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_ground") for leg in a1.LEG_NAMES]
        )
        self._tables = tuple(tables)  # the kernel's argument (`semloco.jit`: plain tuples)
        self._grip: tuple | None = None

    def set_grip(self, grid: GripGrid) -> None:
        """The grip of the tiles under the world's window."""
        grip = np.ascontiguousarray(np.atleast_2d(grid.grip), float)
        self._grip = (float(grid.x0_m), float(grid.y0_m), float(grid.tile_m), grip)

    def place(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Put every plate under its foot now: the tangent plane and grip of the ground at the
        point the foot sphere would touch (its centre less a radius along the normal there)."""
        if self._grip is None:
            raise RuntimeError("the plates need the window's grip first (FootGround.set_grip)")
        self._place_plates(
            data.xpos, self.feet, data.mocap_pos, data.mocap_quat, self.mocap, model.geom_friction,
            self.plates, self._tables, self._grip,
        )  # fmt: skip

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.place(model, data)


@kernel
def _unit_normal(h: float, dhdx: float, dhdy: float) -> tuple[float, float, float, float]:
    """Ground height and unit normal (h, nx, ny, nz) from its height and slope."""
    norm = math.sqrt(dhdx * dhdx + dhdy * dhdy + 1.0)
    return h, -dhdx / norm, -dhdy / norm, 1.0 / norm


@kernel
def _touch_xy(cx: float, cy: float, ground: tuple[float, float, float]) -> tuple[float, float]:
    """Where a foot centred over (cx, cy) would touch ground of height and slope ``ground``
    there: one fixed-point step from the point below the centre. Exact on a plane, and on a
    stone's face it is the face the foot meets, not the ground beside it."""
    _, nx, ny, _ = _unit_normal(*ground)
    return cx - FOOT_RADIUS_M * nx, cy - FOOT_RADIUS_M * ny


@kernel
def _lay_plate(leg, tx, ty, ground, mocap_pos, mocap_quat, mocap, friction, plates, grip) -> None:
    """Plate ``leg`` on the tangent plane at (tx, ty) of ground of height and slope ``ground``
    there, with the grip of its tile; ``grip`` is a `GripGrid` as a plain tuple."""
    h, nx, ny, nz = _unit_normal(*ground)
    k = mocap[leg]
    mocap_pos[k, 0], mocap_pos[k, 1], mocap_pos[k, 2] = tx, ty, h
    # the quaternion turning z onto the unit normal n is ∝ (1 + n_z, −n_y, n_x, 0)
    qn = math.sqrt((1.0 + nz) * (1.0 + nz) + ny * ny + nx * nx)
    mocap_quat[k, 0], mocap_quat[k, 1] = (1.0 + nz) / qn, -ny / qn
    mocap_quat[k, 2], mocap_quat[k, 3] = nx / qn, 0.0
    x0, y0, tile_m, grips = grip
    row = min(max(math.floor((ty - y0) / tile_m), 0), grips.shape[0] - 1)
    col = min(max(math.floor((tx - x0) / tile_m), 0), grips.shape[1] - 1)
    friction[plates[leg], 0] = grips[row, col]


# `FootGround.place` on each kind of ground, one kernel each: a kernel taking the height
# function as an argument would be compiled anew in every process (numba caches no kernel
# whose arguments include a function)


@kernel
def _place_on_trail(xpos, feet, mocap_pos, mocap_quat, mocap, friction, plates, tables, grip) -> None:
    """`FootGround.place` on a trail, in place; ``tables`` is a `HeightTables` as a plain tuple."""
    for leg in range(feet.shape[0]):
        cx, cy = xpos[feet[leg], 0], xpos[feet[leg], 1]
        tx, ty = _touch_xy(cx, cy, height_at(tables, cx, cy))
        ground = height_at(tables, tx, ty)
        _lay_plate(leg, tx, ty, ground, mocap_pos, mocap_quat, mocap, friction, plates, grip)


@kernel
def _place_on_field(xpos, feet, mocap_pos, mocap_quat, mocap, friction, plates, tables, grip) -> None:
    """`FootGround.place` on a field, in place; ``tables`` is a `FieldTables` as a plain tuple."""
    for leg in range(feet.shape[0]):
        cx, cy = xpos[feet[leg], 0], xpos[feet[leg], 1]
        tx, ty = _touch_xy(cx, cy, field_height_at(tables, cx, cy))
        ground = field_height_at(tables, tx, ty)
        _lay_plate(leg, tx, ty, ground, mocap_pos, mocap_quat, mocap, friction, plates, grip)


_PLACERS = {HeightTables: _place_on_trail, FieldTables: _place_on_field}
"""The plates' kernel of each kind of ground tables."""
