"""Layouts: how a trail or a field is cut into the height-field tiles of `semloco.terrain.world`.

`semloco.terrain.world.TiledWorld` owns the MuJoCo side (the model, the tiles' ids, streaming
and writing tiles); a layout owns the geometry, with no MuJoCo in it: which tiles make the
window around a point, each tile's heights, centre, class, grip and look, the class at any
point (x, y), and the layer table the feet's drag reads. Two layouts exist:

- `TrailLayout`: a trail is a strip along +x whose class does not depend on y; its tiles are
  ``tile_length_m`` long and the trail's width wide, a window of ``tiles`` of them running
  from ``tiles_behind`` behind the robot (`WorldConfig`);
- `FieldLayout`: a field's tiles are squares of ``tile_m``, a window of ``tiles_across ×
  tiles_across`` of them centred on the robot's tile (`FieldWorldConfig`).

Tile keys are opaque to the world: a trail's tile number, a field's (row, column).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.drag import LayerGrid
from semloco.terrain.field import FieldSpec
from semloco.terrain.field_heights import FieldHeights
from semloco.terrain.foot_ground import (
    DEFAULT_FIELD_FOOT_CONTACT,
    DEFAULT_FOOT_CONTACT,
    FOOT_CONTACT_MODES,
    TILE_BIT,
    GripGrid,
)
from semloco.terrain.heights import (
    LAYER_PATCH_M,
    TerrainHeights,
    check_resolved,
    patch_layer_height,
    tile_friction,
)
from semloco.terrain.seams import Seam
from semloco.terrain.trail import TrailSpec

MAX_TEXTURE_VARIANTS = 10
MAX_CLASSES = 100
"""Limits that keep `semloco.terrain.world.texture_seed` of two terrain seeds apart
(``10 * class + variant < 1000``)."""

PARKED_Z_M = -50.0
"""Height of a tile slot that holds no tile (out of sight and out of reach)."""


def _layer_rows(classes: list[TerrainClass]) -> np.ndarray:
    """(n, 3): each class's drag coefficient, layer height and catch (none without a layer)."""
    catch = [t.layer_catch_npm2 if t.layer_height_m > 0 else 0.0 for t in classes]
    rows = [[t.layer_drag_nspm2, t.layer_height_m, c] for t, c in zip(classes, catch, strict=True)]
    return np.array(rows, dtype=float).reshape(-1, 3)


def _check_classes(classes: list[TerrainClass], what: str, spacing_m: float) -> None:
    if len(classes) > MAX_CLASSES:
        raise ValueError(f"a {what} may hold at most {MAX_CLASSES} classes, got {len(classes)}")
    for cls in classes:
        check_resolved(cls, spacing_m)


def _check_foot_contact(foot_contact: str) -> None:
    if foot_contact not in FOOT_CONTACT_MODES:
        raise ValueError(f"foot_contact must be one of {FOOT_CONTACT_MODES}, got {foot_contact!r}")


def _check_variants(variants: int) -> None:
    if not 1 <= variants <= MAX_TEXTURE_VARIANTS:
        # the texture seed gives the variant one decimal digit (`texture_seed`)
        raise ValueError(f"texture_variants must be within [1, {MAX_TEXTURE_VARIANTS}], got {variants}")


@dataclass(frozen=True)
class WorldConfig:
    """Geometry of a trail's streamed window.

    Attributes
    ----------
    tile_length_m : length of one height-field tile along the trail.
    tiles : tiles in the window; ``tiles_behind`` of them stay behind the robot.
    width_m : width of the trail.
    resolution_x_m, resolution_y_m : height-field sample spacing along and across the trail
        (coarser across: the camera looks along the trail, and triangles cost render time).
    elevation_m : height range one tile can hold (slope over a tile plus bumps).
    texture_variants : textures per class, at most 10 (tiles pick one by their seed).
    texture_size_px, texture_tile_m : texture resolution and its size on the ground.
    start_x_m : distance along the trail where the robot starts.
    foot_contact : what the feet stand on (`semloco.terrain.foot_ground.FOOT_CONTACT_MODES`):
        ``"hfield"``, the height field's prisms (MuJoCo's own collision), or ``"surface"``, a
        plate per foot on the continuous ground under it (`FootGround`: no prism walls to
        wedge a foot; the default, `DEFAULT_FOOT_CONTACT`). The rest of the robot always
        collides with the height field.
    """

    tile_length_m: float = 0.5
    tiles: int = 32
    tiles_behind: int = 6
    width_m: float = 4.0
    resolution_x_m: float = 0.05
    resolution_y_m: float = 0.08
    elevation_m: float = 0.6
    texture_variants: int = 3
    texture_size_px: int = 256
    texture_tile_m: float = 1.0
    start_x_m: float = 1.5
    foot_contact: str = DEFAULT_FOOT_CONTACT

    def __post_init__(self):
        _check_foot_contact(self.foot_contact)
        if self.tiles_behind >= self.tiles - 4:
            raise ValueError(f"tiles_behind={self.tiles_behind} leaves no window ahead of {self.tiles} tiles")
        if self.tile_length_m < 2 * self.resolution_x_m:
            raise ValueError("tile_length_m must span at least two height samples")
        _check_variants(self.texture_variants)

    @property
    def ncol(self) -> int:
        return round(self.tile_length_m / self.resolution_x_m) + 1

    @property
    def nrow(self) -> int:
        return round(self.width_m / self.resolution_y_m) + 1


@dataclass(frozen=True)
class FieldWorldConfig:
    """Geometry of a field's streamed window.

    Attributes
    ----------
    tile_m : side of one square height-field tile (a field's ``cell_m`` must be a whole
        number of tiles).
    tiles_across : tiles along each side of the window (odd: the robot's tile is its centre),
        so the ground reaches at least ``tile_m · (tiles_across − 1) / 2`` ahead in every
        direction (6 m by default: beyond the ground the camera sees sky, which a speed map
        must not take for ground; the trail's window reaches 13 m ahead).
    resolution_m : height-field sample spacing along x and y (the robot may head anywhere,
        so one spacing; the trail's along-track 0.05 m).
    elevation_m : height range one tile can hold.
    texture_variants, texture_size_px, texture_tile_m : as `WorldConfig`.
    foot_contact : what the feet stand on, as `WorldConfig`'s: ``"hfield"`` (the default on a
        field, `DEFAULT_FIELD_FOOT_CONTACT`) or ``"surface"``, a plate per foot on the field's
        continuous ground (`FootGround`).
    """

    tile_m: float = 2.0
    tiles_across: int = 7
    resolution_m: float = 0.05
    elevation_m: float = 0.6
    texture_variants: int = 3
    texture_size_px: int = 256
    texture_tile_m: float = 1.0
    foot_contact: str = DEFAULT_FIELD_FOOT_CONTACT

    def __post_init__(self):
        _check_foot_contact(self.foot_contact)
        if self.tiles_across < 3 or self.tiles_across % 2 == 0:
            raise ValueError(f"tiles_across must be odd and ≥ 3, got {self.tiles_across}")
        steps = self.tile_m / self.resolution_m
        if not (self.resolution_m > 0 and steps >= 2 and abs(steps - round(steps)) < 1e-9):
            raise ValueError(
                f"tile_m={self.tile_m} must be a whole number (≥ 2) of resolution_m={self.resolution_m}"
            )
        _check_variants(self.texture_variants)

    @property
    def samples(self) -> int:
        """Height samples along each side of a tile."""
        return round(self.tile_m / self.resolution_m) + 1

    @property
    def tiles(self) -> int:
        """Tiles in the window."""
        return self.tiles_across**2


class TrailLayout:
    """A trail cut into tiles along x (see the module docstring).

    Parameters
    ----------
    trail : the trail.
    catalogue : terrain classes by name (must cover the trail).
    seed : the terrain seed (bumps, grip patches, texture variants).
    config : the window's geometry.
    """

    def __init__(
        self,
        trail: TrailSpec,
        catalogue: dict[str, TerrainClass],
        seed: int,
        config: WorldConfig | None = None,
    ):
        trail.validate(catalogue)
        self.spec, self.catalogue, self.seed = trail, catalogue, int(seed)
        self.config = cfg = config or WorldConfig()
        self.classes = [catalogue[name] for name in trail.terrains()]
        _check_classes(self.classes, "trail", max(cfg.resolution_x_m, cfg.resolution_y_m))
        self.heights = TerrainHeights(trail, catalogue, seed)
        self.model_name = f"a1_{trail.name}"
        self.slots = cfg.tiles
        self.tile_half_size_m = (cfg.tile_length_m / 2, cfg.width_m / 2, cfg.elevation_m)
        self.tile_samples = (cfg.nrow, cfg.ncol)
        self.unplaced_z_m = 0.0  # where the model holds its slots before the first layout
        self.foot_contact = cfg.foot_contact
        # feet on plates: the tiles answer only the rest of the robot (`add_plates`)
        self.contact_bits = TILE_BIT if cfg.foot_contact == "surface" else 1
        self.num_tiles = math.ceil(trail.length_m / cfg.tile_length_m)
        self.start_xy_m = (cfg.start_x_m, 0.0)

    def window(self, x_m: float, y_m: float) -> int:
        """The key of the window around (x, y): its first tile (clamped to the trail)."""
        first = math.floor(x_m / self.config.tile_length_m) - self.config.tiles_behind
        return int(min(max(first, 0), max(self.num_tiles - self.config.tiles, 0)))

    def window_tiles(self, first: int) -> list[int]:
        """The tiles of the window starting at tile ``first``, in order."""
        return list(range(first, min(first + self.config.tiles, self.num_tiles)))

    def tile_heights(self, tile: int) -> np.ndarray:
        """Heights (nrow, ncol) of tile ``tile``: rows along y, columns along x."""
        cfg = self.config
        x0 = tile * cfg.tile_length_m
        xs = x0 + np.linspace(0.0, cfg.tile_length_m, cfg.ncol)
        ys = np.linspace(-cfg.width_m / 2, cfg.width_m / 2, cfg.nrow)
        X, Y = np.meshgrid(xs, ys)
        return self.heights(X, Y)

    def tile_centre(self, tile: int) -> tuple[float, float]:
        return tile * self.config.tile_length_m + self.config.tile_length_m / 2, 0.0

    def tile_look(self, tile: int) -> tuple[str, int]:
        """The tile's class and the number that picks its texture variant: its segment's, so
        a stretch looks uniform and two stretches differ."""
        centre = self.tile_centre(tile)[0]
        return self.spec.terrain_at(centre), int(self.spec.segment_index(centre))

    def seams(self, tiles: list[int]) -> list[Seam]:
        """The edges across the trail between neighbours of ``tiles`` whose classes differ."""
        half, length, have = self.config.width_m / 2, self.config.tile_length_m, set(tiles)
        return [
            Seam(t, t + 1, ((t + 1) * length, -half), ((t + 1) * length, half), (1.0, 0.0))
            for t in tiles
            if t + 1 in have and self.tile_look(t)[0] != self.tile_look(t + 1)[0]
        ]

    def grip_grid(self, tiles: list[int], grips: np.ndarray) -> GripGrid:
        """The grip ``grips`` of the window's ``tiles`` (`window_tiles`) as the plates read it:
        one row of consecutive tiles."""
        tile_m = self.config.tile_length_m
        return GripGrid(tiles[0] * tile_m, 0.0, tile_m, np.asarray(grips, float)[None, :])

    def grip_tile(self, x_m: float, y_m: float) -> int:
        """The tile whose grip the ground at (x, y) has."""
        return math.floor(x_m / self.config.tile_length_m)

    def tile_grip(self, tile: int) -> float:
        """Sliding friction of tile ``tile`` (its class at the centre, `tile_friction`)."""
        centre_m = (tile + 0.5) * self.config.tile_length_m
        return tile_friction(self.catalogue[self.spec.terrain_at(centre_m)], self.seed, tile)

    def terrain_at(self, x_m: float, y_m: float) -> str:
        """The class at (x, y): the trail's at ``x``."""
        return self.spec.terrain_at(x_m)

    def stand_probe(self, x_m: float, y_m: float) -> tuple[list[float], list[float]]:
        """Points whose highest ground a robot placed at (x, y) stands over (along the trail)."""
        return [x_m - 0.2, x_m, x_m + 0.2], [0.0, 0.0, 0.0]

    def layers(self) -> LayerGrid:
        """One row of cells following the trail's slope profile: one per segment, and one per
        `LAYER_PATCH_M` patch on a segment whose layer height varies (`patch_layer_height`)."""
        classes = [self.catalogue[s.terrain] for s in self.spec.segments]
        rows = _layer_rows(classes)
        starts, base, slopes = self.spec.altitude_profile()
        ends = np.append(starts[1:], self.spec.length_m)
        patch_m = LAYER_PATCH_M
        cells = []  # (c, h, altitude at the cell's start, slope, catch, start) per cell
        for i, cls in enumerate(classes):
            c, h, catch = rows[i]
            cuts, varies = [float(starts[i])], cls.layer_height_spread > 0.0 and h > 0.0
            if varies:
                first, last = math.floor(starts[i] / patch_m) + 1, math.ceil(ends[i] / patch_m)
                cuts += [k * patch_m for k in range(first, last)]
            for x0 in cuts:
                patch = math.floor(x0 / patch_m + 1e-9)
                height = patch_layer_height(cls, self.seed, patch) if varies else h
                cells.append((c, height, base[i] + slopes[i] * (x0 - starts[i]), slopes[i], catch, x0))
        c, h, alt, slope, catch, x0 = np.array(cells, float).T
        table = np.column_stack([c, h, np.maximum(h, 1e-6), alt, slope, catch, x0])
        return LayerGrid(x0.copy(), np.zeros(1), table[None], 0.0, float(self.spec.length_m))


class FieldLayout:
    """A field cut into square tiles (see the module docstring).

    Parameters
    ----------
    field : the field.
    catalogue : terrain classes by name (must cover the field).
    seed : the terrain seed (bumps, grip patches, texture variants).
    config : the window's geometry (the field's ``cell_m`` must be a whole number of tiles).
    """

    def __init__(
        self,
        field: FieldSpec,
        catalogue: dict[str, TerrainClass],
        seed: int,
        config: FieldWorldConfig | None = None,
    ):
        field.validate(catalogue)
        self.spec, self.catalogue, self.seed = field, catalogue, int(seed)
        self.config = cfg = config or FieldWorldConfig()
        per_cell = field.cell_m / cfg.tile_m
        if abs(per_cell - round(per_cell)) > 1e-9 or per_cell < 1:
            raise ValueError(
                f"field {field.name!r}: cell_m={field.cell_m} must be a whole number of "
                f"tiles of {cfg.tile_m} m"
            )
        self.classes = [catalogue[name] for name in field.terrains()]
        _check_classes(self.classes, "field", cfg.resolution_m)
        self.heights = FieldHeights(field, catalogue, self.seed)
        ny, nx = field.shape
        self.tiles_shape = (round(ny * per_cell), round(nx * per_cell))  # tiles along y, x
        self.model_name = f"a1_field_{field.name}"
        self.slots = cfg.tiles
        self.tile_half_size_m = (cfg.tile_m / 2, cfg.tile_m / 2, cfg.elevation_m)
        self.tile_samples = (cfg.samples, cfg.samples)
        self.unplaced_z_m = PARKED_Z_M
        self.foot_contact = cfg.foot_contact
        # feet on plates: the tiles answer only the rest of the robot (`add_plates`)
        self.contact_bits = TILE_BIT if cfg.foot_contact == "surface" else 1
        self.start_xy_m = field.start_xy_m

    def window(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The key of the window around (x, y): the (row, column) of the tile holding it."""
        t = self.config.tile_m
        return math.floor(y_m / t), math.floor(x_m / t)

    def window_tiles(self, centre: tuple[int, int]) -> list[tuple[int, int]]:
        """The field's tiles within ``tiles_across // 2`` of ``centre``, in (row, column) order."""
        r, (nty, ntx) = self.config.tiles_across // 2, self.tiles_shape
        return [
            (iy, ix)
            for iy in range(max(centre[0] - r, 0), min(centre[0] + r + 1, nty))
            for ix in range(max(centre[1] - r, 0), min(centre[1] + r + 1, ntx))
        ]

    def tile_heights(self, tile: tuple[int, int]) -> np.ndarray:
        """Heights (n, n) of tile (row, column): rows along y, columns along x."""
        iy, ix = tile
        t = self.config.tile_m
        s = np.linspace(0.0, t, self.config.samples)
        X, Y = np.meshgrid(ix * t + s, iy * t + s)
        return self.heights(X, Y)

    def tile_centre(self, tile: tuple[int, int]) -> tuple[float, float]:
        iy, ix = tile
        return (ix + 0.5) * self.config.tile_m, (iy + 0.5) * self.config.tile_m

    def tile_look(self, tile: tuple[int, int]) -> tuple[str, int]:
        """The tile's class and the number that picks its texture variant: its declared
        region's, so a region looks uniform and two regions of one class differ."""
        x, y = self.tile_centre(tile)
        j, i = self.spec.cell_of(x, y)
        return self.spec.terrain_at(x, y), self.spec.regions[int(j)][int(i)] + 1

    def seams(self, tiles: list[tuple[int, int]]) -> list[Seam]:
        """The edges between neighbours of ``tiles`` (along x, then along y) whose classes differ."""
        t, have = self.config.tile_m, set(tiles)
        out = []
        for iy, ix in tiles:
            for n, start, end, normal in (
                ((iy, ix + 1), ((ix + 1) * t, iy * t), ((ix + 1) * t, (iy + 1) * t), (1.0, 0.0)),
                ((iy + 1, ix), (ix * t, (iy + 1) * t), ((ix + 1) * t, (iy + 1) * t), (0.0, 1.0)),
            ):
                if n in have and self.tile_look(n)[0] != self.tile_look((iy, ix))[0]:
                    out.append(Seam((iy, ix), n, start, end, normal))
        return out

    def grip_grid(self, tiles: list[tuple[int, int]], grips: np.ndarray) -> GripGrid:
        """The grip ``grips`` of the window's ``tiles`` (`window_tiles`: a rectangle of them,
        row by row) as the plates read it."""
        rows = len({iy for iy, _ in tiles})
        (iy0, ix0), t = tiles[0], self.config.tile_m
        return GripGrid(ix0 * t, iy0 * t, t, np.asarray(grips, float).reshape(rows, -1))

    def grip_tile(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The tile whose grip the ground at (x, y) has (the nearest edge tile's outside)."""
        nty, ntx = self.tiles_shape
        iy, ix = self.window(x_m, y_m)
        return min(max(iy, 0), nty - 1), min(max(ix, 0), ntx - 1)

    def tile_grip(self, tile: tuple[int, int]) -> float:
        """Sliding friction of a tile (its class at the centre, `tile_friction`)."""
        iy, ix = tile
        cls = self.catalogue[self.spec.terrain_at(*self.tile_centre(tile))]
        return tile_friction(cls, self.seed, iy * self.tiles_shape[1] + ix)

    def terrain_at(self, x_m: float, y_m: float) -> str:
        """The class at (x, y) (the nearest edge cell's outside the field)."""
        return self.spec.terrain_at(x_m, y_m)

    def stand_probe(self, x_m: float, y_m: float) -> tuple[list[float], list[float]]:
        """Points whose highest ground a robot placed at (x, y) stands over (a cross: it may
        face anywhere)."""
        return [x_m - 0.2, x_m, x_m + 0.2, x_m, x_m], [y_m, y_m, y_m, y_m - 0.2, y_m + 0.2]

    def layers(self) -> LayerGrid:
        """One cell per class cell of the (level) field."""
        ny, nx = self.spec.shape
        classes = [self.catalogue[n] for r in self.spec.cells for n in r]
        if any(cls.layer_height_spread > 0.0 for cls in classes):
            return self._patch_layers()
        rows = _layer_rows(classes)
        c, h, catch = rows.T
        zero = np.zeros_like(c)
        table = np.column_stack([c, h, np.maximum(h, 1e-6), zero, zero, catch, zero])
        cell = float(self.spec.cell_m)
        return LayerGrid(
            np.arange(nx) * cell, np.arange(ny) * cell, np.ascontiguousarray(table.reshape(ny, nx, 7)),
            0.0, math.inf,
        )  # fmt: skip

    def _patch_layers(self) -> LayerGrid:
        """One cell per `LAYER_PATCH_M` patch, each patch's layer height its own
        (`patch_layer_height`; patch ``iy · columns + ix``)."""
        width_m, depth_m = self.spec.size_m
        nx, ny = math.ceil(width_m / LAYER_PATCH_M - 1e-9), math.ceil(depth_m / LAYER_PATCH_M - 1e-9)
        table = np.zeros((ny, nx, 7))
        rows = {n: _layer_rows([self.catalogue[n]])[0] for n in self.spec.terrains()}
        for iy in range(ny):
            for ix in range(nx):
                name = self.spec.terrain_at((ix + 0.5) * LAYER_PATCH_M, (iy + 0.5) * LAYER_PATCH_M)
                cls, (c, _, catch) = self.catalogue[name], rows[name]
                h = patch_layer_height(cls, self.seed, iy * nx + ix)
                table[iy, ix, [0, 1, 2, 5]] = c, h, max(h, 1e-6), catch
        starts = np.arange(max(nx, ny)) * LAYER_PATCH_M
        return LayerGrid(starts[:nx].copy(), starts[:ny].copy(), table, 0.0, math.inf)
