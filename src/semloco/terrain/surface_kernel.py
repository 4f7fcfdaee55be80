"""The ground height at one point, compiled: what `semloco.terrain.heights.TerrainHeights` (a
trail) and `semloco.terrain.field_heights.FieldHeights` (a field) compute with numpy over
arrays, as kernels over `HeightTables` and `FieldTables`.

The foot plates (`semloco.terrain.foot_ground.FootGround`) ask for the ground under four feet
before every physics substep, two points a foot; numpy's per-call overhead made that the
largest cost of a step. The kernels evaluate the same functions point by point, with their
exact slope (the plates lie on the tangent plane): `height_at` a trail's (the slope profile,
each segment's bumps, the blend at segment boundaries), `field_height_at` a field's (each
cell's class's bumps, the blend at cell edges and corners where the class changes), both
through `bump_at`, one patch's bumps (sinusoids shaped by the class, cobbles). They agree
with the numpy functions to rounding (`tests/test_foot_ground.py`, `tests/test_field_plates.py`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from semloco.jit import kernel


class HeightTables(NamedTuple):
    """Everything the height of a trail's ground depends on, per segment ``i``.

    ``bounds_m`` (n + 1,): segment starts and the trail's end; ``base_m``, ``slope``: the slope
    profile (altitude ``base + slope · (x − start)``); ``kx``, ``ky``, ``phase`` (n,
    components): the sinusoids; ``amplitude_m``, ``stones``, ``stone_cap_m``: their shaping;
    ``cobbles`` (3, n): cobble height, radius and spacing (m); ``blend_m``: the fade at
    boundaries; ``salt``: the cobbles' hash key from the terrain seed.
    """

    bounds_m: np.ndarray
    base_m: np.ndarray
    slope: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    phase: np.ndarray
    amplitude_m: np.ndarray
    stones: np.ndarray
    stone_cap_m: np.ndarray
    cobbles: np.ndarray
    blend_m: float
    salt: int


class FieldTables(NamedTuple):
    """Everything the height of a field's ground depends on, per class ``c`` of the field.

    ``cell_m``: the side of a class cell; ``index`` (ny, nx) int64: each cell's class (row
    ``j`` along y, column ``i`` along x); ``differs`` (ny, nx, 8) bool: whether each neighbour
    of a cell holds another class, edges (−x, +x, −y, +y) then corners (−x −y, +x −y, −x +y,
    +x +y); ``kx``, ``ky``, ``phase``, ``amplitude_m``, ``stones``, ``stone_cap_m``,
    ``cobbles``, ``salt``: the bumps, as in `HeightTables` with a class for a segment;
    ``blend_m``: the fade at class changes.
    """

    cell_m: float
    index: np.ndarray
    differs: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    phase: np.ndarray
    amplitude_m: np.ndarray
    stones: np.ndarray
    stone_cap_m: np.ndarray
    cobbles: np.ndarray
    blend_m: float
    salt: int


_MIX = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


@kernel
def _hash_unit(salt: int, patch: int, i: int, j: int, k: int) -> float:
    """`semloco.terrain.cobbles._hash_unit` of five integer keys."""
    h = np.uint64(0)
    for key in (salt, patch, i, j, k):
        h = (h ^ np.uint64(np.int64(key))) * _MIX
        h ^= h >> np.uint64(30)
        h *= _M1
        h ^= h >> np.uint64(27)
        h *= _M2
        h ^= h >> np.uint64(31)
    return float(h >> np.uint64(11)) / float(1 << 53)


@kernel
def _cobble_at(t, patch: int, x: float, y: float) -> tuple[float, float, float]:
    """`semloco.terrain.cobbles.cobble_heights` at one point of patch ``patch`` (a trail's
    segment, a field's class), and its slope (d/dx, d/dy): the tallest stone's there."""
    height, radius, spacing = t.cobbles[0, patch], t.cobbles[1, patch], t.cobbles[2, patch]
    if height <= 0.0:
        return 0.0, 0.0, 0.0
    ci, cj = math.floor(x / spacing), math.floor(y / spacing)
    best, bx, by = 0.0, 0.0, 0.0
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            i, j = ci + di, cj + dj
            # a stone's centre lies in its cell: skip cells wholly beyond a radius
            gx = max(i * spacing - x, 0.0, x - (i + 1) * spacing)
            gy = max(j * spacing - y, 0.0, y - (j + 1) * spacing)
            if gx * gx + gy * gy >= radius * radius:
                continue
            cx = (i + _hash_unit(t.salt, patch, i, j, 1)) * spacing
            cy = (j + _hash_unit(t.salt, patch, i, j, 2)) * spacing
            d = math.hypot(x - cx, y - cy)
            if d >= radius:
                continue
            tall = height * (0.5 + 0.5 * _hash_unit(t.salt, patch, i, j, 3))
            bell = tall * 0.5 * (1.0 + math.cos(math.pi * d / radius))
            if bell > best:
                best = bell
                dbell = -tall * 0.5 * math.sin(math.pi * d / radius) * math.pi / radius
                bx = dbell * (x - cx) / d if d > 0.0 else 0.0
                by = dbell * (y - cy) / d if d > 0.0 else 0.0
    return best, bx, by


@kernel
def bump_at(t, patch: int, x: float, y: float) -> tuple[float, float, float]:
    """`semloco.terrain.heights.Bumps` of patch ``patch`` at one point, and its slope (d/dx,
    d/dy); ``t`` is any tables holding the bumps' fields (`HeightTables`, `FieldTables`)."""
    components = t.kx.shape[1]
    norm = math.sqrt(components / 2)
    noise, noise_dx, noise_dy = 0.0, 0.0, 0.0
    for c in range(components):
        arg = t.kx[patch, c] * x + t.ky[patch, c] * y + t.phase[patch, c]
        noise += math.sin(arg)
        slope = math.cos(arg)
        noise_dx += slope * t.kx[patch, c]
        noise_dy += slope * t.ky[patch, c]
    noise, noise_dx, noise_dy = noise / norm, noise_dx / norm, noise_dy / norm
    stones = t.stones[patch]
    up = max(noise, 0.0)
    shaped = (1 - stones) * noise + stones * (2.0 * up**1.5 - 0.5)
    gain = (1 - stones) + stones * 3.0 * math.sqrt(up)  # d shaped / d noise
    half = 0.5 * t.amplitude_m[patch]
    bump, bump_dx, bump_dy = half * shaped, half * gain * noise_dx, half * gain * noise_dy
    cap = t.stone_cap_m[patch]
    if cap > 0.0 and bump > 0.0:
        th = math.tanh(bump / cap)
        bump, bump_dx, bump_dy = cap * th, (1.0 - th * th) * bump_dx, (1.0 - th * th) * bump_dy
    cobble, cobble_dx, cobble_dy = _cobble_at(t, patch, x, y)
    return bump + cobble, bump_dx + cobble_dx, bump_dy + cobble_dy


@kernel
def height_at(tables, x: float, y: float) -> tuple[float, float, float]:
    """The ground height (m) at (x, y) and its slope (dh/dx, dh/dy); ``tables`` is a
    `HeightTables` as a plain tuple."""
    t = HeightTables(*tables)
    bounds = t.bounds_m
    n = bounds.shape[0] - 1
    seg = 0
    while seg < n - 1 and bounds[seg + 1] <= x:
        seg += 1
    # the slope profile holds its ends beyond the trail; x clipped to it falls in segment seg too
    xa = min(max(x, 0.0), bounds[n])
    altitude = t.base_m[seg] + t.slope[seg] * (xa - bounds[seg])
    altitude_dx = t.slope[seg] if 0.0 < x < bounds[n] else 0.0
    to_edge, edge_dx = x - bounds[seg], 1.0
    if bounds[seg + 1] - x < to_edge:
        to_edge, edge_dx = bounds[seg + 1] - x, -1.0
    if seg == 0 and x - bounds[seg] < to_edge:  # the first segment fades only at its end
        to_edge, edge_dx = bounds[seg + 1] - x, -1.0
    if seg == n - 1:  # the last only at its start
        to_edge, edge_dx = x - bounds[seg], 1.0
    blend, blend_dx = to_edge / t.blend_m, edge_dx / t.blend_m
    if blend <= 0.0 or blend >= 1.0:
        blend, blend_dx = min(max(blend, 0.0), 1.0), 0.0
    bump, bump_dx, bump_dy = bump_at(t, seg, x, y)
    return (
        altitude + bump * blend,
        altitude_dx + bump_dx * blend + bump * blend_dx,
        bump_dy * blend,
    )


@kernel
def _cell_blend(t, j: int, i: int, u: float, v: float) -> tuple[float, float, float]:
    """The fade of cell (j, i)'s bumps at (u, v) inside it, and its slope (d/dx, d/dy): 1
    inside its class, falling to 0 over ``blend_m`` at an edge or corner where the class changes."""
    cell = t.cell_m
    w, h = cell - u, cell - v  # to the +x and +y edges
    # distances to the edges and corners in `differs`' order, and the numerators of their slope
    dist = (u, w, v, h, math.hypot(u, v), math.hypot(w, v), math.hypot(u, h), math.hypot(w, h))
    along_x = (1.0, -1.0, 0.0, 0.0, u, -w, u, -w)
    along_y = (0.0, 0.0, 1.0, -1.0, v, v, -h, -h)
    nearest, k = math.inf, -1
    for c in range(8):
        if t.differs[j, i, c] and dist[c] < nearest:
            nearest, k = dist[c], c
    blend = nearest / t.blend_m
    if not 0.0 < blend < 1.0:  # flat: no change near (inf), or at or past the fade's ends
        return min(max(blend, 0.0), 1.0), 0.0, 0.0
    scale = t.blend_m if k < 4 else t.blend_m * nearest  # a corner's distance: a hypot, > 0 here
    return blend, along_x[k] / scale, along_y[k] / scale


@kernel
def field_height_at(tables, x: float, y: float) -> tuple[float, float, float]:
    """A field's ground height (m) at (x, y) and its slope (dh/dx, dh/dy); ``tables`` is a
    `FieldTables` as a plain tuple. Beyond the field the nearest edge cell's class holds on."""
    t = FieldTables(*tables)
    ny, nx = t.index.shape
    cell = t.cell_m
    i = min(max(math.floor(x / cell), 0), nx - 1)
    j = min(max(math.floor(y / cell), 0), ny - 1)
    blend, blend_dx, blend_dy = _cell_blend(t, j, i, x - i * cell, y - j * cell)
    bump, bump_dx, bump_dy = bump_at(t, t.index[j, i], x, y)
    return bump * blend, bump_dx * blend + bump * blend_dx, bump_dy * blend + bump * blend_dy
