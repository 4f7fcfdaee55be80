"""Cobbles: sparse stones standing out of a class's ground, a seeded continuous function of (x, y).

A class's bumps (`semloco.terrain.heights.TerrainHeights`) are a sum of sinusoids: every
stretch of ground is as rough as every other, so a blind trot meets the same risk at every
step. Real stony ground also has single stones, taller than the rest and a stride or more
apart, that a foot swung low and fast catches. ``cobble_height_m`` / ``cobble_radius_m`` /
``cobble_spacing_m`` add them: on a grid of ``spacing`` cells, each cell holds one stone at a
seeded position inside it, of height ``u · height`` (``u`` uniform in [0.5, 1]), shaped as a
cosine bell of ``radius``. The position, height and presence of a stone depend only on the
terrain seed, the class's segment and the cell, so a world always rebuilds the same stones,
and the function is evaluated pointwise (height field tiles, foot plates, drag) without a
stored list.
"""

from __future__ import annotations

import numpy as np

_MIX = np.uint64(0x9E3779B97F4A7C15)


def _hash_unit(*keys: np.ndarray) -> np.ndarray:
    """A uniform number in [0, 1) per element, from integer keys (splitmix64 finaliser)."""
    with np.errstate(over="ignore"):
        h = np.zeros(np.broadcast(*keys).shape, np.uint64)
        for key in keys:
            h = (h ^ np.asarray(key).astype(np.uint64)) * _MIX
            h ^= h >> np.uint64(30)
            h *= np.uint64(0xBF58476D1CE4E5B9)
            h ^= h >> np.uint64(27)
            h *= np.uint64(0x94D049BB133111EB)
            h ^= h >> np.uint64(31)
    return (h >> np.uint64(11)).astype(np.float64) / float(1 << 53)


def cobble_heights(
    x: np.ndarray,
    y: np.ndarray,
    seed: int,
    segment: np.ndarray,
    height_m: np.ndarray,
    radius_m: np.ndarray,
    spacing_m: np.ndarray,
) -> np.ndarray:
    """Height (m) the cobbles add at points (x, y) of the given trail segments.

    ``height_m``, ``radius_m`` and ``spacing_m`` are per point (the class of its segment; a
    zero height means no cobbles there). Where two stones overlap the taller one counts.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    out = np.zeros(np.broadcast(x, y).shape)
    live = height_m > 0.0
    if not np.any(live):
        return out
    xs, ys, seg = x[live], y[live], segment[live]
    h, r, s = height_m[live], radius_m[live], spacing_m[live]
    ci, cj = np.floor(xs / s).astype(np.int64), np.floor(ys / s).astype(np.int64)
    best = np.zeros(xs.shape)
    salt = np.int64(seed) & np.int64(0x7FFFFFFFFFFF)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            i, j = ci + di, cj + dj
            cx = (i + _hash_unit(salt, seg, i, j, 1)) * s
            cy = (j + _hash_unit(salt, seg, i, j, 2)) * s
            tall = h * (0.5 + 0.5 * _hash_unit(salt, seg, i, j, 3))
            d = np.hypot(xs - cx, ys - cy)
            bell = np.where(d < r, 0.5 * (1.0 + np.cos(np.pi * np.minimum(d / r, 1.0))), 0.0)
            best = np.maximum(best, tall * bell)
    out[live] = best
    return out
