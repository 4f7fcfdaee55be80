"""`FieldWorld`: an A1 on a field of semantic terrain, built once and streamed in two dimensions.

Like `semloco.terrain.world.TerrainWorld` for a trail, the ground is a window of height-field
tiles that moves with the robot, so a step costs the same on a small field and a large one.
Here the window is a square of ``tiles_across × tiles_across`` tiles centred on the robot's
tile: when the robot crosses a tile edge in x or y, the tiles that fell out of the window are
rewritten as the ones that came into it (heights, friction, texture, label). Tiles never cross
a class cell (``cell_m`` is a whole number of tiles), so each tile has one class: its grip
(`semloco.terrain.heights.tile_friction`, one patch per tile), its texture (one variant per
declared region) and its RUGD label. Textures, materials, lighting and the chase camera are the
trail world's (`semloco.terrain.world.add_view`, `add_class_materials`), and
`semloco.terrain.drag.LayerDrag` reads a field's class grid, so a class feels and looks the
same on a field as on a trail.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from semloco.robot.model_check import load_robot_spec
from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.field import FieldSpec
from semloco.terrain.field_heights import FieldHeights
from semloco.terrain.heights import check_resolved, tile_friction
from semloco.terrain.rugd import RUGD_SKY, RUGD_VOID
from semloco.terrain.world import (
    MAX_CLASSES,
    MAX_TEXTURE_VARIANTS,
    add_class_materials,
    add_tile,
    add_view,
    paint_class_textures,
)

_PARKED_Z_M = -50.0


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
    texture_variants, texture_size_px, texture_tile_m : as `semloco.terrain.world.WorldConfig`.
    """

    tile_m: float = 2.0
    tiles_across: int = 7
    resolution_m: float = 0.05
    elevation_m: float = 0.6
    texture_variants: int = 3
    texture_size_px: int = 256
    texture_tile_m: float = 1.0

    def __post_init__(self):
        if self.tiles_across < 3 or self.tiles_across % 2 == 0:
            raise ValueError(f"tiles_across must be odd and ≥ 3, got {self.tiles_across}")
        steps = self.tile_m / self.resolution_m
        if not (self.resolution_m > 0 and steps >= 2 and abs(steps - round(steps)) < 1e-9):
            raise ValueError(
                f"tile_m={self.tile_m} must be a whole number (≥ 2) of resolution_m={self.resolution_m}"
            )
        if not 1 <= self.texture_variants <= MAX_TEXTURE_VARIANTS:
            raise ValueError(
                f"texture_variants must be within [1, {MAX_TEXTURE_VARIANTS}], got {self.texture_variants}"
            )

    @property
    def samples(self) -> int:
        """Height samples along each side of a tile."""
        return round(self.tile_m / self.resolution_m) + 1

    @property
    def tiles(self) -> int:
        """Tiles in the window."""
        return self.tiles_across**2

    # `semloco.terrain.heights.check_resolved` reads a trail config's two spacings
    @property
    def resolution_x_m(self) -> float:
        return self.resolution_m

    @property
    def resolution_y_m(self) -> float:
        return self.resolution_m


class FieldWorld:
    """The A1 on a streamed field: the MuJoCo model, tile bookkeeping and terrain queries.

    Parameters
    ----------
    field : the field to lay out.
    catalogue : terrain classes by name (must cover the field).
    seed : the terrain seed (bumps, texture images, friction patches).
    config : window geometry.
    model_path : A1 MJCF (default: the shipped one).
    textures : paint the class textures now (False: black until `paint_textures`).
    """

    foot_ground = None  # feet always collide with the height field on a field

    def __init__(
        self,
        field: FieldSpec,
        catalogue: dict[str, TerrainClass],
        seed: int = 0,
        config: FieldWorldConfig | None = None,
        model_path: Path | str | None = None,
        textures: bool = True,
    ):
        field.validate(catalogue)
        self.field = field
        self.catalogue = catalogue
        self.config = cfg = config or FieldWorldConfig()
        self.seed = int(seed)
        per_cell = field.cell_m / cfg.tile_m
        if abs(per_cell - round(per_cell)) > 1e-9 or per_cell < 1:
            raise ValueError(
                f"field {field.name!r}: cell_m={field.cell_m} must be a whole number of "
                f"tiles of {cfg.tile_m} m"
            )
        self.classes = [catalogue[name] for name in field.terrains()]
        if len(self.classes) > MAX_CLASSES:
            raise ValueError(f"a field may hold at most {MAX_CLASSES} classes, got {len(self.classes)}")
        for cls in self.classes:
            check_resolved(cls, cfg)
        self._class_index = {c.name: i for i, c in enumerate(self.classes)}
        self.heights = FieldHeights(field, catalogue, self.seed)
        ny, nx = field.shape
        self.tiles_shape = (round(ny * per_cell), round(nx * per_cell))  # tiles along y, x
        self.model = self._build(model_path)
        self.textures_painted = False
        if textures:
            self.paint_textures()
        m = self.model
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"tile{k}") for k in range(cfg.tiles)]
        self.tile_geoms = np.array(ids)
        self._tile_bodies = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"tile{k}") for k in range(cfg.tiles)]
        )
        self._tile_hfields = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_HFIELD, f"tile{k}") for k in range(cfg.tiles)]
        )
        self._materials = np.array(
            [
                [
                    mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MATERIAL, f"{c.name}_{v}")
                    for v in range(cfg.texture_variants)
                ]
                for c in self.classes
            ]
        )
        self.tile_index = np.full((cfg.tiles, 2), -1)  # (iy, ix) of the field tile each slot holds
        self.hfield_versions = np.zeros(m.nhfield, dtype=np.int64)  # bumped on every rewrite
        self.geom_labels = np.full(m.ngeom, RUGD_VOID, dtype=np.int32)
        self._centre: tuple[int, int] | None = None
        self._grip: dict[tuple[int, int], float] = {}
        self.reset(*field.start_xy_m)

    # --- model building -------------------------------------------------------------------
    def _build(self, model_path) -> mujoco.MjModel:
        spec = load_robot_spec(model_path)
        add_view(spec, f"a1_field_{self.field.name}")
        add_class_materials(spec, self.classes, self.config)
        cfg, half = self.config, self.config.tile_m / 2
        for k in range(cfg.tiles):
            add_tile(
                spec, f"tile{k}", (half, half, cfg.elevation_m), (cfg.samples, cfg.samples),
                (-100.0 - k, 0.0, _PARKED_Z_M), f"{self.classes[0].name}_0",
            )  # fmt: skip
        return spec.compile()

    def paint_textures(self) -> None:
        """Write the class textures into the model (once; before a renderer uploads them)."""
        if not self.textures_painted:
            paint_class_textures(self.model, self.classes, self.seed, self.config)
            self.textures_painted = True

    # --- streaming ----------------------------------------------------------------------------
    def _tile_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        t = self.config.tile_m
        return math.floor(y_m / t), math.floor(x_m / t)

    def reset(self, x_m: float, y_m: float) -> None:
        """Lay out the window of tiles around the point (x, y)."""
        self.tile_index[:] = -1
        self._centre = None
        self.update(x_m, y_m)

    def update(self, x_m: float, y_m: float) -> bool:
        """Recycle tiles so the window stays centred on (x, y); True when any tile changed."""
        centre = self._tile_of(x_m, y_m)
        if centre == self._centre:
            return False
        r, (nty, ntx) = self.config.tiles_across // 2, self.tiles_shape
        wanted = {
            (iy, ix)
            for iy in range(centre[0] - r, centre[0] + r + 1)
            for ix in range(centre[1] - r, centre[1] + r + 1)
            if 0 <= iy < nty and 0 <= ix < ntx
        }
        held = {tuple(t) for t in self.tile_index.tolist() if t[0] >= 0}
        free = [s for s, t in enumerate(self.tile_index.tolist()) if tuple(t) not in wanted or t[0] < 0]
        for tile in sorted(wanted - held):
            self._write_tile(free.pop(), tile)
        for slot in free:  # outside the field: park out of the way
            self.tile_index[slot] = -1
            self.model.body_pos[self._tile_bodies[slot]] = [-100.0 - slot, 0.0, _PARKED_Z_M]
        self._centre = centre
        return True

    def _write_tile(self, slot: int, tile: tuple[int, int]) -> None:
        cfg, m = self.config, self.model
        iy, ix = tile
        Z = self.heights.tile(ix, iy, cfg)
        base = float(Z.min()) - 0.01
        hf = self._tile_hfields[slot]
        adr = m.hfield_adr[hf]
        m.hfield_data[adr : adr + Z.size] = np.clip((Z - base) / cfg.elevation_m, 0.0, 1.0).ravel()
        centre_x, centre_y = (ix + 0.5) * cfg.tile_m, (iy + 0.5) * cfg.tile_m
        m.body_pos[self._tile_bodies[slot]] = [centre_x, centre_y, base]
        cls = self.terrain_at(centre_x, centre_y)
        g = self.tile_geoms[slot]
        m.geom_friction[g] = [self._tile_grip(iy, ix), 0.02, 0.01]
        j, i = self.field.cell_of(centre_x, centre_y)
        region = self.field.regions[int(j)][int(i)]
        # one texture variant per declared region: a region looks uniform, two regions differ
        variant = ((region + 1) * 7919 + self.seed) % cfg.texture_variants
        m.geom_matid[g] = self._materials[self._class_index[cls.name], variant]
        self.geom_labels[g] = cls.rugd_id
        self.tile_index[slot] = tile
        self.hfield_versions[hf] += 1

    # --- queries ---------------------------------------------------------------------------
    def terrain_at(self, x_m: float, y_m: float) -> TerrainClass:
        """The class at the point (x, y) (the nearest edge cell's outside the field)."""
        return self.catalogue[self.field.terrain_at(x_m, y_m)]

    def ground_height(self, x_m, y_m) -> np.ndarray:
        """Ground height at points (x, y) (m)."""
        return self.heights(x_m, y_m)

    def grip_at(self, x_m, y_m) -> np.ndarray:
        """Sliding friction of the ground at points (x, y) (their tiles')."""
        x, y = np.broadcast_arrays(np.asarray(x_m, float), np.asarray(y_m, float))
        return np.array(
            [self._tile_grip(*self._tile_of(a, b)) for a, b in zip(x.ravel(), y.ravel(), strict=True)]
        )

    def _tile_grip(self, iy: int, ix: int) -> float:
        """The friction of field tile (iy, ix), computed once (`tile_friction` draws a generator)."""
        nty, ntx = self.tiles_shape
        key = iy, ix = min(max(iy, 0), nty - 1), min(max(ix, 0), ntx - 1)
        grip = self._grip.get(key)
        if grip is None:
            t = self.config.tile_m
            cls = self.terrain_at((ix + 0.5) * t, (iy + 0.5) * t)
            grip = self._grip[key] = tile_friction(cls, self.seed, iy * ntx + ix)
        return grip

    def background_label(self) -> int:
        return RUGD_SKY
