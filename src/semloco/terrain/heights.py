"""The ground's shape and grip: bumps as a seeded continuous height function, friction per tile.

`TerrainHeights` gives the ground height anywhere on a trail; `semloco.terrain.layouts`
samples it into the world's height-field tiles. `check_resolved` refuses bumps finer than those
samples, and `tile_friction` gives each tile its grip.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.cobbles import cobble_heights
from semloco.terrain.surface_kernel import HeightTables
from semloco.terrain.trail import TrailSpec

BLEND_M = 0.3
"""Bumps fade out over this distance on both sides of a class boundary (m)."""
COMPONENTS = 16
"""Random sinusoids per segment in the height function."""
WAVELENGTH_SPREAD = (0.6, 1.6)
"""Each sinusoid's wavenumber is the class's ``2π / roughness_wavelength_m`` times a factor
drawn uniformly from this range, so the shortest wavelength is the class's / 1.6."""


def check_resolved(cls: TerrainClass, spacing_m: float) -> None:
    """Raise `ValueError` if the class's bumps are finer than a height field whose samples lie
    ``spacing_m`` apart (the coarser of its two axes) can hold.

    The shortest bump component (``roughness_wavelength_m / 1.6``) needs at least two samples
    per wavelength along both axes. Finer bumps alias into one-sample spikes and crevices
    narrower than the foot, where it wedges between the height field's prisms. A cobble's
    bell needs a radius of at least 1.5 samples for the same reason.
    """
    spacing = float(spacing_m)
    if cls.cobble_height_m > 0.0 and cls.cobble_radius_m < 1.5 * spacing - 1e-12:
        raise ValueError(
            f"terrain {cls.name!r}: cobble_radius_m = {cls.cobble_radius_m} is finer than the height "
            f"field resolves (1.5 samples of {spacing} m); use cobble_radius_m ≥ {1.5 * spacing:.3f}"
        )
    if cls.roughness_m == 0.0:
        return
    shortest = cls.roughness_wavelength_m / WAVELENGTH_SPREAD[1]
    if shortest < 2.0 * spacing - 1e-12:
        raise ValueError(
            f"terrain {cls.name!r}: roughness_wavelength_m = {cls.roughness_wavelength_m} gives bumps "
            f"down to {shortest:.3f} m, finer than the height field resolves (2 samples of {spacing} m); "
            f"use roughness_wavelength_m ≥ {2.0 * spacing * WAVELENGTH_SPREAD[1]:.3f} or a finer "
            "world resolution"
        )


class Bumps:
    """Seeded bumps, one set per patch of ground (a trail's segment, a field's class).

    Each patch draws, in order, `COMPONENTS` wavenumbers (the class's ``2π /
    roughness_wavelength_m`` times `WAVELENGTH_SPREAD`), directions and phases from one
    generator of the terrain seed; its bumps are the sinusoids' sum, shaped by the class
    (`shaped_bumps`), plus its cobbles.

    Parameters
    ----------
    classes : the class of each patch, in patch order.
    seed : the terrain seed.
    """

    def __init__(self, classes: list[TerrainClass], seed: int):
        rng = np.random.default_rng(seed)
        n = len(classes)
        self.seed = int(seed)
        self.kx, self.ky, self.phase = (np.empty((n, COMPONENTS)) for _ in range(3))
        for i, cls in enumerate(classes):
            k = 2 * np.pi / cls.roughness_wavelength_m * rng.uniform(*WAVELENGTH_SPREAD, COMPONENTS)
            angle = rng.uniform(0, np.pi, COMPONENTS)
            self.kx[i], self.ky[i] = k * np.cos(angle), k * np.sin(angle)
            self.phase[i] = rng.uniform(0, 2 * np.pi, COMPONENTS)
        self.amplitude = np.array([float(c.roughness_m) for c in classes])
        self.stones = np.array([float(c.stones) for c in classes])
        self.stone_cap = np.array([float(c.stone_height_m) for c in classes])
        # per patch: cobble height, radius, spacing (m)
        self.cobbles = np.array(
            [[c.cobble_height_m, c.cobble_radius_m, c.cobble_spacing_m] for c in classes], float
        ).T.reshape(3, n)
        self._capped = bool(np.any(self.stone_cap > 0.0))  # any class with a stone_height_m
        self._cobbled = bool(np.any(self.cobbles[0] > 0.0))

    def __call__(self, patch: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bump heights (m) at points (x, y) of the given patches (matching shapes)."""
        arg = self.kx[patch] * x[..., None] + self.ky[patch] * y[..., None] + self.phase[patch]
        noise = np.sin(arg).sum(axis=-1) / math.sqrt(COMPONENTS / 2)  # ~unit variance
        cap = self.stone_cap[patch] if self._capped else None
        bump = shaped_bumps(noise, self.stones[patch], self.amplitude[patch], cap)
        if self._cobbled:
            h, r, sp = self.cobbles[:, patch]
            bump = bump + cobble_heights(x, y, self.seed, patch, h, r, sp)
        return bump

    def table_fields(self) -> dict[str, np.ndarray | int]:
        """The bumps' fields of the compiled evaluators' tables (`HeightTables`,
        `semloco.terrain.surface_kernel.FieldTables`), by name: ``kx``, ``ky``, ``phase``,
        ``amplitude_m``, ``stones``, ``stone_cap_m``, ``cobbles``, ``salt``."""
        return {
            "kx": self.kx,
            "ky": self.ky,
            "phase": self.phase,
            "amplitude_m": self.amplitude,
            "stones": self.stones,
            "stone_cap_m": self.stone_cap,
            "cobbles": np.ascontiguousarray(self.cobbles),
            # the cobbles' hash key, as `cobble_heights` derives it from the seed
            "salt": int(np.int64(self.seed) & np.int64(0x7FFFFFFFFFFF)),
        }


class TerrainHeights:
    """The trail's ground height as a continuous, seeded function of world (x, y): the slope
    profile plus each segment's `Bumps`, faded out over `BLEND_M` at segment boundaries."""

    def __init__(self, trail: TrailSpec, catalogue: dict[str, TerrainClass], seed: int):
        self.trail = trail
        self.seed = int(seed)
        self.bumps = Bumps([catalogue[seg.terrain] for seg in trail.segments], seed)
        n = len(trail.segments)
        self.bounds = np.array([trail.segment_start(i) for i in range(n)] + [trail.length_m])

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height at points (x, y) (any matching shapes)."""
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        i = self.trail.segment_index(x)
        to_edge = np.minimum(x - self.bounds[i], self.bounds[i + 1] - x)
        first, last = i == 0, i == len(self.bounds) - 2
        to_edge = np.where(first & (x - self.bounds[i] < to_edge), self.bounds[i + 1] - x, to_edge)
        to_edge = np.where(last, np.minimum(x - self.bounds[i], np.inf), to_edge)
        blend = np.clip(to_edge / BLEND_M, 0.0, 1.0)
        return self.trail.altitude(x) + self.bumps(i, x, y) * blend

    def tables(self) -> HeightTables:
        """This function's numbers for the compiled point evaluator
        (`semloco.terrain.surface_kernel.height_at`)."""
        _, base, slope = self.trail.altitude_profile()
        return HeightTables(
            bounds_m=self.bounds.astype(float),
            base_m=np.asarray(base, float),
            slope=np.asarray(slope, float),
            blend_m=float(BLEND_M),
            **self.bumps.table_fields(),
        )


def shaped_bumps(noise: np.ndarray, stones, amplitude_m, stone_cap_m=None) -> np.ndarray:
    """Bump heights (m) from unit-variance ``noise``: rolling for ``stones = 0``, sharp-topped
    for ``stones = 1``, scaled by half the amplitude; where ``stone_cap_m`` > 0 the tallest
    stones saturate at it (smoothly, tanh). Arguments broadcast against ``noise``."""
    # stony classes: sharp-topped bumps; smooth classes: rolling ones
    shaped = (1 - stones) * noise + stones * (2.0 * np.maximum(noise, 0.0) ** 1.5 - 0.5)
    bump = 0.5 * amplitude_m * shaped
    if stone_cap_m is not None:
        cap = stone_cap_m
        safe = np.where(cap > 0.0, cap, 1.0)
        bump = np.where((cap > 0.0) & (bump > 0.0), safe * np.tanh(bump / safe), bump)
    return bump


def tile_friction(cls: TerrainClass, terrain_seed: int, tile: int) -> float:
    """Sliding friction of one tile: the class's, lowered on a patch by up to ``friction_spread``.

    Rock is wet in one place and dry a step further, loose gravel rolls here and packs there:
    each tile draws ``u`` uniform in [0, 1) from (terrain seed, tile), so a world is the same
    every time it is built, and its friction is ``friction · (1 − friction_spread · u)``.
    """
    if cls.friction_spread == 0.0:
        return float(cls.friction)
    u = np.random.default_rng((terrain_seed, tile)).random()
    return float(cls.friction * (1.0 - cls.friction_spread * u))


LAYER_PATCH_M = 0.5
"""Side (m) of the square patches whose layer heights differ (`patch_layer_height`): about a
trot's stride, so consecutive steps of one foot land in different patches."""

LAYER_STREAM = 1
"""Third entry of a patch's generator seed for its layer height: a stream apart from the tile's
friction draw (``(terrain seed, tile)``), so turning one on leaves the other's draws alone."""


def patch_layer_height(cls: TerrainClass, terrain_seed: int, patch: int) -> float:
    """Layer height (m) of one `LAYER_PATCH_M` patch: the class's, varied by up to
    ``layer_height_spread``.

    Stems in a stand of tall grass are flattened, grazed or sparse in one place and stand full
    a stride on: each patch draws ``u`` uniform in [0, 1) from (terrain seed, patch,
    `LAYER_STREAM`), and its layer is ``layer_height_m · (1 − spread · u)`` high. The class's
    height is its full stand's, the tallest a patch gets, so a swing that clears the full stand
    clears every patch, and one that does not is caught on some patches, not on all.
    """
    if cls.layer_height_spread == 0.0 or cls.layer_height_m == 0.0:
        return float(cls.layer_height_m)
    u = np.random.default_rng((terrain_seed, patch, LAYER_STREAM)).random()
    return float(cls.layer_height_m * (1.0 - cls.layer_height_spread * u))
