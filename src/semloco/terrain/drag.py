"""`LayerDrag`: vegetation and mud resist a foot moving through their layer, every physics substep.

The callback runs before each substep (two per 2.5 ms control tick), so its per-foot
arithmetic is a compiled kernel (`semloco.jit`): on arrays of four, numpy's per-call overhead
costs more than the arithmetic. It computes the same IEEE operations, in the same order, as
the array form ``F = −c · clip(top − (z − r), 0, h)² / max(h, 10⁻⁶) · Δp / dt``. What lies
under the feet comes from a `LayerGrid`, the same table for a trail and a field (the world's
`semloco.terrain.world.TiledWorld.layers`, built by its layout).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from semloco.jit import kernel
from semloco.robot import a1

FOOT_RADIUS_M = 0.02
"""The A1's foot sphere: its bottom (centre height minus this) is what dips into the layer."""

TREAD_BAND_M = 0.02
"""A foot whose bottom is this close to the ground under the layer treads the stems down: the
stems it had gathered are left under it (its catch starts afresh when it next moves)."""


class LayerGrid(NamedTuple):
    """The vegetation / mud layer over the ground, as the feet's drag kernel reads it.

    The plane is cut into cells: column ``i`` starts at ``x_starts_m[i]``, row ``j`` at
    ``y_starts_m[j]`` (both ascending; a point before the first start, or after the last,
    belongs to the edge cell). ``table[j, i]`` holds that cell's drag coefficient ``c``
    (N·s/m²), layer height ``h`` (m), ``max(h, 10⁻⁶)``, the ground's altitude at the cell's
    start, its slope along x (rise per metre), the catch ``k`` (N/m²) and the cell's
    ``x`` start; the layer's top at ``x`` is ``altitude + slope · (clip(x, x_lo_m, x_hi_m) −
    start) + h``.
    """

    x_starts_m: np.ndarray
    y_starts_m: np.ndarray
    table: np.ndarray
    x_lo_m: float
    x_hi_m: float


class DragState(NamedTuple):
    """What `LayerDrag` keeps from substep to substep (arrays updated in place by the kernel).

    ``counters``: substeps so far, any foot over a class with a layer (as of the last
    refresh), whether a previous position is held, whether a force is held. Per foot:
    ``prev`` its position at the previous substep, ``under`` the layer under it (c, h,
    max(h, 10⁻⁶), top, catch), ``force`` the force last applied, ``anchor`` where a caught
    foot went into the layer (valid where ``caught``).
    """

    counters: np.ndarray
    prev: np.ndarray
    under: np.ndarray
    force: np.ndarray
    anchor: np.ndarray
    caught: np.ndarray

    @classmethod
    def empty(cls) -> DragState:
        n = a1.NUM_LEGS
        z3 = np.zeros((n, 3))
        return cls(
            np.zeros(4, np.int64), z3, np.zeros((n, 5)), z3.copy(), np.zeros((n, 2)), np.zeros(n, bool)
        )


_CALLS, _LAYERED, _HOLDS_PREV, _HOLDS_FORCE = range(4)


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
    layers : the layer over the world's ground (`semloco.terrain.world.TiledWorld.layers`).
    model : the world's MuJoCo model (for the foot body ids).
    refresh_every : substeps between refreshes of the class and layer top under each foot.
    """

    def __init__(self, layers: LayerGrid, model: mujoco.MjModel, refresh_every: int = 2):
        self.layers = LayerGrid(
            np.ascontiguousarray(layers.x_starts_m, float),
            np.ascontiguousarray(layers.y_starts_m, float),
            np.ascontiguousarray(layers.table, float),
            float(layers.x_lo_m),
            float(layers.x_hi_m),
        )
        if self.layers.table.shape != (len(self.layers.y_starts_m), len(self.layers.x_starts_m), 7):
            raise ValueError(
                f"layer table must be (rows, columns, 7) = ({len(self.layers.y_starts_m)}, "
                f"{len(self.layers.x_starts_m)}, 7), got {self.layers.table.shape}"
            )
        self._layers = tuple(self.layers)  # the kernel's argument (`semloco.jit`: plain tuples)
        self.refresh_every = max(int(refresh_every), 1)
        self.feet = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in a1.FOOT_BODIES])
        table = self.layers.table
        self._any_layer = bool((table[..., 0] > 0).any() or (table[..., 5] > 0).any())
        self.reset()

    def reset(self) -> None:
        """Forget the previous foot positions and forces (after the robot is placed anew)."""
        self.state = DragState.empty()
        self._state = tuple(self.state)

    @property
    def last_force_n(self) -> np.ndarray:
        """(4, 3) force (N, world frame) applied to each foot before the last substep."""
        held = self.state.counters[_HOLDS_FORCE]
        return self.state.force.copy() if held else np.zeros((a1.NUM_LEGS, 3))

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if self._any_layer:
            _drag_substep(
                data.xpos, data.xfrc_applied, self.feet, self._layers, self._state, self.refresh_every,
                model.opt.timestep,
            )  # fmt: skip


@kernel
def _drag_substep(xpos, xfrc, feet, layers, state, refresh_every, dt):
    """One substep of `LayerDrag`: refresh what is under the feet every ``refresh_every`` calls,
    then push each foot (or let go when off the layered ground), all in place. ``layers`` and
    ``state`` are the fields of a `LayerGrid` and a `DragState`, as plain tuples."""
    layers, state = LayerGrid(*layers), DragState(*state)
    counters = state.counters
    pos = np.empty((feet.shape[0], 3))
    for j in range(feet.shape[0]):
        pos[j] = xpos[feet[j]]
    if counters[_CALLS] % refresh_every == 0:
        counters[_LAYERED] = _under_feet(pos, layers, state.under)
    counters[_CALLS] += 1
    held_prev = counters[_HOLDS_PREV]
    counters[_HOLDS_PREV] = 1
    if not held_prev or not counters[_LAYERED]:
        if counters[_HOLDS_FORCE]:
            # leaving the layered ground (the last substep pushed): feet and stems let go
            for j in range(feet.shape[0]):
                xfrc[feet[j], 0] = xfrc[feet[j], 1] = xfrc[feet[j], 2] = 0.0
            counters[_HOLDS_FORCE] = 0
            state.caught[:] = False
    else:
        state.force[:] = _layer_forces(pos, state, dt, xfrc, feet)
        counters[_HOLDS_FORCE] = 1
    state.prev[:] = pos


@kernel
def _cell(starts, v) -> int:
    """The index of the last of the ascending ``starts`` at or before ``v`` (0 before the first)."""
    lo, hi = 0, starts.shape[0]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if starts[mid] <= v:
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def _under_feet(pos, layers, under) -> bool:
    """The layer under each foot into ``under`` (c, h, max(h, 1e-6), top, catch); whether any
    foot is over a class with a layer.

    The layer follows the slope profile; its bumps (≤ 1.5 cm on layered classes) are small
    against the layer and cost 40 µs a query, so they are left out.
    """
    layered = False
    table = layers.table
    for leg in range(pos.shape[0]):
        x = pos[leg, 0]
        row = table[_cell(layers.y_starts_m, pos[leg, 1]), _cell(layers.x_starts_m, x)]
        x_in = min(max(x, layers.x_lo_m), layers.x_hi_m)
        c, h, h_div, base, slope, catch, start = row[0], row[1], row[2], row[3], row[4], row[5], row[6]
        under[leg, 0], under[leg, 1], under[leg, 2] = c, h, h_div
        under[leg, 3] = base + slope * (x_in - start) + h
        under[leg, 4] = catch
        layered = layered or c > 0 or catch > 0
    return layered


@kernel
def _layer_forces(pos, state, dt, xfrc, feet) -> np.ndarray:
    """Each foot's layer force (4, 3), also written into ``xfrc``; updates the catch anchors."""
    prev, under, anchor, caught = state.prev, state.under, state.anchor, state.caught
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
