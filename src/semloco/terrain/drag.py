"""`LayerDrag`: vegetation and mud resist a foot moving through their layer, every physics substep.

The callback runs before each substep (two per 2.5 ms control tick), so its per-foot
arithmetic is a compiled kernel (`semloco.jit`): on arrays of four, numpy's per-call overhead
costs more than the arithmetic. It computes the same IEEE operations, in the same order, as
the array form ``F = −c · clip(top − (z − r), 0, h)² / max(h, 10⁻⁶) · Δp / dt``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from semloco.jit import kernel
from semloco.robot import a1

if TYPE_CHECKING:
    from semloco.terrain.world import TerrainWorld

FOOT_RADIUS_M = 0.02
"""The A1's foot sphere: its bottom (centre height minus this) is what dips into the layer."""

TREAD_BAND_M = 0.02
"""A foot whose bottom is this close to the ground under the layer treads the stems down: the
stems it had gathered are left under it (its catch starts afresh when it next moves)."""


class LayerDrag:
    """Vegetation / mud resistance on the feet, applied before each physics substep.

    For a foot whose sphere dips into a class's layer (``h`` = ``layer_height_m`` above the
    ground), ``F = −c · depth²/h · v_foot`` (``c`` = ``layer_drag_nspm2``, ``depth`` clipped to
    the layer), horizontal only: stems and mud get denser lower down and resist a foot
    sweeping through them rather than one moving up or down along them, so a foot swung high
    escapes most of it, with ``v_foot`` from the foot's displacement since the previous
    substep. The ground height and class under each foot are refreshed every
    ``refresh_every`` substeps (once per control tick): they change over centimetres, the
    force over milliseconds.

    Classes with a ``layer_catch_npm2`` (``k``) also *catch* a foot that sweeps through the
    layer below its top: the foot gathers stems as it goes, and the first ones bend furthest,
    so their pull back towards where it left the ground (or went below the top) grows with
    the square of the distance swept, ``F = −k · |d| · d``. A foot that rises above the top
    sheds them and is free; one that treads the ground (`TREAD_BAND_M`) leaves them under it.
    So a swing whose apex clears the top gathers stems only on its way up and down, one that
    stays below the top gathers them over its whole stride (a quarter of the stride gathered
    costs a sixteenth of the pull of a whole one): this is how too low a swing height gets a
    robot stuck in deep grass.

    Parameters
    ----------
    world : the terrain world: a `TerrainWorld` (its trail's segments and catalogue give each
        class's layer) or a `semloco.terrain.field_world.FieldWorld` (its field's class cells).
    model : the world's MuJoCo model (for the foot body ids).
    refresh_every : substeps between refreshes of the class and layer top under each foot.
    """

    def __init__(self, world: TerrainWorld, model: mujoco.MjModel, refresh_every: int = 2):
        self.world = world
        self.refresh_every = max(int(refresh_every), 1)
        self.feet = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in a1.FOOT_BODIES])
        field = getattr(world, "field", None)
        # a trail's layers per segment, a field's per class cell (row-major)
        names = (
            [s.terrain for s in world.trail.segments]
            if field is None
            else [n for r in field.cells for n in r]
        )
        classes = [world.catalogue[name] for name in names]
        layer = np.array([float(t.layer_height_m) for t in classes])
        coef = np.array([float(t.layer_drag_nspm2) for t in classes])
        catch = np.array([float(t.layer_catch_npm2) if t.layer_height_m > 0 else 0.0 for t in classes])
        self._any_layer = bool((coef > 0).any() or (catch > 0).any())
        if field is None:
            # the trail's slope profile (`TrailSpec.altitude`), per segment: start, altitude there, slope
            starts, base, slopes = world.trail.altitude_profile()
            # per segment: c, h, max(h, 1e-6), altitude at its start, slope, catch, start
            self._segments = np.column_stack(
                [coef, layer, np.maximum(layer, 1e-6), base, slopes, catch, starts]
            ).astype(float)
            self._length_m = float(world.trail.length_m)
            self._grid, self._cell_m = np.zeros((0, 0, 5)), 1.0
        else:
            # per cell of a level field: c, h, max(h, 1e-6), layer top (= h), catch
            cells = np.column_stack([coef, layer, np.maximum(layer, 1e-6), layer, catch])
            self._grid = np.ascontiguousarray(cells.reshape(*field.shape, 5))
            self._segments, self._length_m, self._cell_m = np.zeros((1, 7)), 0.0, float(field.cell_m)
        self.reset()

    def reset(self) -> None:
        """Forget the previous foot positions and forces (after the robot is placed anew)."""
        # substeps so far, any foot over a class with a layer (as of the last refresh), whether
        # a previous position and a force are held: the kernel's scalars
        self._state = np.zeros(4, np.int64)
        self._prev = np.zeros((a1.NUM_LEGS, 3))
        # per foot: c, h, max(h, 1e-6), top, catch
        self._under = np.zeros((a1.NUM_LEGS, 5))
        self._force = np.zeros((a1.NUM_LEGS, 3))
        # where each caught foot went into the layer (valid where `_caught` is set)
        self._anchor = np.zeros((a1.NUM_LEGS, 2))
        self._caught = np.zeros(a1.NUM_LEGS, bool)

    @property
    def last_force_n(self) -> np.ndarray:
        """(4, 3) force (N, world frame) applied to each foot before the last substep."""
        return self._force.copy() if self._state[_HOLDS_FORCE] else np.zeros((a1.NUM_LEGS, 3))

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if self._any_layer:
            _drag_substep(
                data.xpos, self.feet, self._segments, self._length_m, self._grid, self._cell_m,
                self.refresh_every, model.opt.timestep, data.xfrc_applied, self._state, self._prev,
                self._under, self._anchor, self._caught, self._force,
            )  # fmt: skip


_CALLS, _LAYERED, _HOLDS_PREV, _HOLDS_FORCE = range(4)


@kernel
def _drag_substep(
    xpos, feet, segments, length_m, grid, cell_m, refresh_every, dt, xfrc, state, prev, under, anchor,
    caught, force,
):  # fmt: skip
    """One substep of `LayerDrag`: refresh what is under the feet every ``refresh_every`` calls,
    then push each foot (or let go when off the layered ground), all in place."""
    pos = np.empty((feet.shape[0], 3))
    for j in range(feet.shape[0]):
        pos[j] = xpos[feet[j]]
    if state[_CALLS] % refresh_every == 0:
        if grid.shape[0] > 0:
            state[_LAYERED] = _under_feet_on_field(pos, grid, cell_m, under)
        else:
            state[_LAYERED] = _under_feet(pos, segments, length_m, under)
    state[_CALLS] += 1
    held_prev = state[_HOLDS_PREV]
    state[_HOLDS_PREV] = 1
    if not held_prev or not state[_LAYERED]:
        if state[_HOLDS_FORCE]:
            # leaving the layered ground (the last substep pushed): feet and stems let go
            for j in range(feet.shape[0]):
                xfrc[feet[j], 0] = xfrc[feet[j], 1] = xfrc[feet[j], 2] = 0.0
            state[_HOLDS_FORCE] = 0
            caught[:] = False
    else:
        force[:] = _layer_forces(pos, prev, under, anchor, caught, dt, xfrc, feet)
        state[_HOLDS_FORCE] = 1
    prev[:] = pos


@kernel
def _under_feet(pos, segments, length_m, under) -> bool:
    """The layer under each foot into ``under`` (c, h, max(h, 1e-6), top, catch); whether any
    foot is over a class with a layer.

    The layer follows the slope profile; its bumps (≤ 1.5 cm on layered classes) are small
    against the layer and cost 40 µs a query, so they are left out.
    """
    layered = False
    for leg in range(pos.shape[0]):
        x = pos[leg, 0]
        i = 0  # the segment whose start is the last one at or before x (clamped to the ends)
        while i + 1 < segments.shape[0] and segments[i + 1, 6] <= x:
            i += 1
        x_in = min(max(x, 0.0), length_m)
        c, h, h_div, base, slope, catch, start = segments[i]
        under[leg, 0], under[leg, 1], under[leg, 2] = c, h, h_div
        under[leg, 3] = base + slope * (x_in - start) + h
        under[leg, 4] = catch
        layered = layered or c > 0 or catch > 0
    return layered


@kernel
def _under_feet_on_field(pos, grid, cell_m, under) -> bool:
    """`_under_feet` on a level field: the layer of the class cell under each foot (the
    nearest edge cell's outside the field)."""
    layered = False
    ny, nx = grid.shape[0], grid.shape[1]
    for leg in range(pos.shape[0]):
        i = min(max(int(pos[leg, 0] // cell_m), 0), nx - 1)
        j = min(max(int(pos[leg, 1] // cell_m), 0), ny - 1)
        for k in range(5):
            under[leg, k] = grid[j, i, k]
        layered = layered or grid[j, i, 0] > 0 or grid[j, i, 4] > 0
    return layered


@kernel
def _layer_forces(pos, prev, under, anchor, caught, dt, xfrc, feet) -> np.ndarray:
    """Each foot's layer force (4, 3), also written into ``xfrc``; updates the catch anchors."""
    force = np.zeros((pos.shape[0], 3))
    for j in range(pos.shape[0]):
        x, y, z = pos[j, 0], pos[j, 1], pos[j, 2]
        c, h, h_div, top, catch = under[j, 0], under[j, 1], under[j, 2], under[j, 3], under[j, 4]
        depth = min(max(top - (z - FOOT_RADIUS_M), 0.0), h)
        # denser lower down: the resistance grows with the square of the depth in the layer
        scale = c * depth * depth / h_div
        fx, fy = -scale * ((x - prev[j, 0]) / dt), -scale * ((y - prev[j, 1]) / dt)
        if catch > 0.0 and depth > 0.0 and depth < h - TREAD_BAND_M:
            # the gathered stems' pull on a foot below the top: −k · |d| · d from where it went in
            if not caught[j]:
                caught[j] = True
                anchor[j, 0], anchor[j, 1] = x, y
            dx, dy = x - anchor[j, 0], y - anchor[j, 1]
            pull = catch * math.hypot(dx, dy)
            fx, fy = fx + -pull * dx, fy + -pull * dy
        else:  # above the top (free) or treading the ground (the stems stay under the foot)
            caught[j] = False
        # stems resist a foot sweeping through them, not one sliding along them: no z force
        b = feet[j]
        xfrc[b, 0], xfrc[b, 1], xfrc[b, 2] = fx, fy, 0.0
        force[j, 0], force[j, 1] = fx, fy
    return force
