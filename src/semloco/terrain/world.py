"""`TerrainWorld`: an A1 on a trail of semantic terrain, built once and streamed.

The trail is laid out as a window of height-field *tiles* that moves with the robot: when it
crosses a tile boundary, the tile furthest behind is rewritten as the next one ahead
(heights, friction, texture, label). A step therefore costs the same on a 20 m
course and on the 450 m test trail, and a reset only rewrites the window.

Terrain feel (see `semloco.terrain.catalogue.TerrainClass`):

- grip per tile geom (friction; the tiles' contact priority is above the foot's, so the class's
  friction is the one a foot contact uses), lower on seeded patches where the class has a
  ``friction_spread`` (`tile_friction`); one stiff contact softness for all classes
  (`HFIELD_SOLIMP` says why);
- bumps from a continuous height function of world (x, y): a sum of seeded random
  sinusoids at the class's wavelength, peaked for stony classes, blended to zero over
  `BLEND_M` at class boundaries so neighbouring tiles always meet; bumps must be coarse
  enough for the height field's samples (`check_resolved`);
- `semloco.terrain.drag.LayerDrag`: vegetation and mud resist a foot moving through their
  layer, in proportion to the square of its depth in the layer and its speed, applied before
  every physics substep; a foot swung above the layer escapes it, which is what makes swing
  height matter. (``semloco.terrain.world.LayerDrag`` still works, with a `DeprecationWarning`.)
"""

from __future__ import annotations

import importlib
import math
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from semloco.robot import a1
from semloco.robot.a1 import GROUND_PRIORITY
from semloco.robot.model_check import load_robot_spec
from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.foot_ground import FOOT_CONTACT_MODES, TILE_BIT, FootGround, add_plates
from semloco.terrain.heights import (  # noqa: F401  (re-exported: they lived here)
    BLEND_M,
    COMPONENTS,
    WAVELENGTH_SPREAD,
    TerrainHeights,
    check_resolved,
    tile_friction,
)
from semloco.terrain.rugd import RUGD_SKY, RUGD_VOID
from semloco.terrain.texture import TextureSpec, make_texture
from semloco.terrain.trail import TrailSpec

_MOVED = {"LayerDrag": "semloco.terrain.drag"}

MAX_TEXTURE_VARIANTS = 10
MAX_CLASSES = 100
"""Limits that keep `texture_seed` of two terrain seeds apart (``10 * class + variant < 1000``)."""
HFIELD_SOLREF = (0.02, 1.0)
HFIELD_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""Contact softness of every tile: MuJoCo's stiff default. Softer height-field contacts pull
the 2 cm foot sphere into the field's prisms, where their vertical walls squeeze it with
hundreds of newtons (horizontal normals) and hold it at lift-off; on gravel at 0.95 m/s that
took falls from 1 to 10 per 80 m. Soft ground is felt through `LayerDrag` instead."""


@dataclass(frozen=True)
class WorldConfig:
    """Geometry of the streamed terrain window.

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
        wedge a foot). The rest of the robot always collides with the height field.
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
    foot_contact: str = "hfield"

    def __post_init__(self):
        if self.foot_contact not in FOOT_CONTACT_MODES:
            raise ValueError(f"foot_contact must be one of {FOOT_CONTACT_MODES}, got {self.foot_contact!r}")
        if self.tiles_behind >= self.tiles - 4:
            raise ValueError(f"tiles_behind={self.tiles_behind} leaves no window ahead of {self.tiles} tiles")
        if self.tile_length_m < 2 * self.resolution_x_m:
            raise ValueError("tile_length_m must span at least two height samples")
        if not 1 <= self.texture_variants <= MAX_TEXTURE_VARIANTS:
            # the texture seed gives the variant one decimal digit (`texture_seed`)
            raise ValueError(
                f"texture_variants must be within [1, {MAX_TEXTURE_VARIANTS}], got {self.texture_variants}"
            )

    @property
    def ncol(self) -> int:
        return round(self.tile_length_m / self.resolution_x_m) + 1

    @property
    def nrow(self) -> int:
        return round(self.width_m / self.resolution_y_m) + 1


def texture_seed(terrain_seed: int, class_index: int, variant: int) -> int:
    """The seed of one class texture of a world: distinct for every (terrain seed, class of the
    trail, variant) within `MAX_CLASSES` and `MAX_TEXTURE_VARIANTS`, so worlds of different
    terrain seeds never share a texture (`semloco.terrain.seeds`)."""
    return terrain_seed * 1000 + class_index * 10 + variant


@lru_cache(maxsize=128)
def _texture(spec: TextureSpec, seed: int, size: int) -> bytes:
    return make_texture(spec, seed, size).tobytes()


def add_view(spec: mujoco.MjSpec, model_name: str) -> None:
    """Name, lighting, render limits, sky and the chase camera of a terrain world's model."""
    spec.modelname = model_name
    spec.visual.quality.shadowsize = 0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    # parked tiles sit far away; keep the model's extent robot-sized, else the near clip
    # plane (a fraction of the extent) would cut the ground just in front of the camera
    spec.stat.extent = 1.0
    spec.visual.map.znear = 0.02
    spec.visual.map.zfar = 40.0
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.55, 0.7, 0.9],
        rgb2=[0.95, 0.97, 1.0],
        width=64,
        height=64,
    )
    world = spec.worldbody
    world.add_light(
        name="sun",
        pos=[0, 0, 10],
        dir=[0.3, 0.2, -1],
        castshadow=0,
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.7, 0.7, 0.7],
    )
    trunk = spec.body(a1.TRUNK_BODY)
    trunk.add_camera(
        name="chase",
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
        pos=[-1.6, -1.0, 0.8],
        xyaxes=[0.53, -0.85, 0.0, 0.25, 0.15, 0.96],
        fovy=55,
    )


def add_class_materials(spec: mujoco.MjSpec, classes, cfg) -> None:
    """``cfg.texture_variants`` textures and materials per class, named ``{class}_{variant}``
    (black until `paint_class_textures`)."""
    size = cfg.texture_size_px
    for cls in classes:
        for v in range(cfg.texture_variants):
            tex = spec.add_texture(
                name=f"{cls.name}_{v}",
                type=mujoco.mjtTexture.mjTEXTURE_2D,
                width=size,
                height=size,
                nchannel=3,
            )
            tex.data = bytes(size * size * 3)  # painted by `paint_textures`
            mat = spec.add_material(
                name=f"{cls.name}_{v}",
                texuniform=True,
                texrepeat=[1.0 / cfg.texture_tile_m] * 2,
                specular=0.05,
                shininess=0.1,
            )
            mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{cls.name}_{v}"


def add_tile(
    spec: mujoco.MjSpec,
    name: str,
    half_size_m: tuple[float, float, float],
    samples: tuple[int, int],
    parked_pos_m: tuple[float, float, float],
    material: str,
    contact_bits: int = 1,
) -> None:
    """One streamed height-field tile: an hfield of ``samples`` (rows, columns) spanning
    ``half_size_m`` (half length, half width, elevation range), and a static body ``name``
    holding its geom, parked at ``parked_pos_m`` until placed."""
    half_x, half_y, elevation = half_size_m
    spec.add_hfield(
        name=name, size=[half_x, half_y, elevation, 0.1], nrow=samples[0], ncol=samples[1],
        userdata=[0.0] * (samples[0] * samples[1]),
    )  # fmt: skip
    # one static body per tile, moved through body_pos: MuJoCo precomputes each body's
    # bounding-volume hierarchy in body coordinates, so geoms of one body must not move
    body = spec.worldbody.add_body(name=name, pos=list(parked_pos_m))
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=name,
        material=material,
        priority=GROUND_PRIORITY,  # the class's friction, not the foot's
        solref=HFIELD_SOLREF,
        solimp=HFIELD_SOLIMP,
        contype=contact_bits,
        conaffinity=contact_bits,
    )


def paint_class_textures(m: mujoco.MjModel, classes, seed: int, cfg) -> None:
    """Write the textures of `add_class_materials` into a compiled model (``texture_seed``)."""
    size = cfg.texture_size_px
    for ci, cls in enumerate(classes):
        for v in range(cfg.texture_variants):
            tex = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TEXTURE, f"{cls.name}_{v}")
            adr = m.tex_adr[tex]
            pixels = _texture(cls.texture, texture_seed(seed, ci, v), size)
            m.tex_data[adr : adr + len(pixels)] = np.frombuffer(pixels, np.uint8)


class TerrainWorld:
    """The A1 on a streamed trail: the MuJoCo model, tile bookkeeping and terrain physics.

    Parameters
    ----------
    trail : the trail to lay out.
    catalogue : terrain classes by name (must cover the trail).
    seed : the terrain seed: seeds the bumps, the texture images (`texture_seed`) and which
        variant each segment shows; the same seed builds the same world
        (`semloco.terrain.seeds` says which seeds each use takes).
    config : window geometry.
    model_path : A1 MJCF (default: the shipped one).
    textures : paint the class textures now (False: the model's textures stay black until
        `paint_textures`; generating them is most of the build, and physics never reads them).
    """

    def __init__(
        self,
        trail: TrailSpec,
        catalogue: dict[str, TerrainClass],
        seed: int = 0,
        config: WorldConfig | None = None,
        model_path: Path | str | None = None,
        textures: bool = True,
    ):
        trail.validate(catalogue)
        self.trail = trail
        self.catalogue = catalogue
        self.config = cfg = config or WorldConfig()
        self.seed = seed
        for name in trail.terrains():
            check_resolved(catalogue[name], cfg)
        self.heights = TerrainHeights(trail, catalogue, seed)
        self.classes = [catalogue[name] for name in trail.terrains()]
        if len(self.classes) > MAX_CLASSES:
            raise ValueError(f"a trail may hold at most {MAX_CLASSES} classes, got {len(self.classes)}")
        self._class_index = {c.name: i for i, c in enumerate(self.classes)}
        self.model = self._build(model_path)
        self.textures_painted = False
        if textures:
            self.paint_textures()
        m = self.model
        self.tile_geoms = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"tile{i}") for i in range(cfg.tiles)]
        )
        self._tile_bodies = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"tile{i}") for i in range(cfg.tiles)]
        )
        self._tile_hfields = np.array(
            [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_HFIELD, f"tile{i}") for i in range(cfg.tiles)]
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
        self.tile_index = np.full(cfg.tiles, -1)  # trail tile number held by each slot
        self._grip: dict[int, float] = {}  # trail tile number → its sliding friction (`_tile_grip`)
        self.foot_ground = FootGround(self, m) if cfg.foot_contact == "surface" else None
        """The feet's plates (a ``before_substep`` callback), or None on ``foot_contact="hfield"``."""
        self.hfield_versions = np.zeros(m.nhfield, dtype=np.int64)  # bumped on every rewrite
        # geom id → RUGD label, for segmentation images (robot: void, sky: background)
        self.geom_labels = np.full(m.ngeom, RUGD_VOID, dtype=np.int32)
        self.reset(cfg.start_x_m)

    # --- model building -------------------------------------------------------------------
    def _build(self, model_path) -> mujoco.MjModel:
        spec = load_robot_spec(model_path)
        self._add_view(spec)
        self._add_materials(spec)
        self._add_tiles(spec)
        if self.config.foot_contact == "surface":
            add_plates(spec, self.classes[0].friction, HFIELD_SOLREF, HFIELD_SOLIMP)
        return spec.compile()

    def _add_view(self, spec: mujoco.MjSpec) -> None:
        add_view(spec, f"a1_{self.trail.name}")

    def _add_materials(self, spec: mujoco.MjSpec) -> None:
        add_class_materials(spec, self.classes, self.config)

    def _add_tiles(self, spec: mujoco.MjSpec) -> None:
        """The window's height fields, one static body and geom each, parked until placed."""
        cfg = self.config
        # feet on plates: the tiles answer only the rest of the robot (`add_plates`)
        bits = TILE_BIT if cfg.foot_contact == "surface" else 1
        for i in range(cfg.tiles):
            half_size = (cfg.tile_length_m / 2, cfg.width_m / 2, cfg.elevation_m)
            add_tile(
                spec, f"tile{i}", half_size, (cfg.nrow, cfg.ncol), (-100.0 - i, 0.0, 0.0),
                f"{self.classes[0].name}_0", bits,
            )  # fmt: skip

    def paint_textures(self) -> None:
        """Write the class textures into the model (once; before a renderer uploads them)."""
        if self.textures_painted:
            return
        paint_class_textures(self.model, self.classes, self.seed, self.config)
        self.textures_painted = True

    # --- streaming ----------------------------------------------------------------------------
    @property
    def num_trail_tiles(self) -> int:
        return math.ceil(self.trail.length_m / self.config.tile_length_m)

    def _window_start(self, x_m: float) -> int:
        first = math.floor(x_m / self.config.tile_length_m) - self.config.tiles_behind
        return int(min(max(first, 0), max(self.num_trail_tiles - self.config.tiles, 0)))

    def reset(self, x_m: float) -> None:
        """Lay out the window of tiles around trail position ``x_m``."""
        self.tile_index[:] = -1
        self._place_window(self._window_start(x_m))

    def update(self, x_m: float) -> bool:
        """Recycle tiles so the window stays around ``x_m``; True when any tile changed."""
        first = self._window_start(x_m)
        if first == self._first:
            return False
        self._place_window(first)
        return True

    def _place_window(self, first: int) -> None:
        wanted = range(first, min(first + self.config.tiles, self.num_trail_tiles))
        held = {t: s for s, t in enumerate(self.tile_index) if t >= 0}
        free = [s for s, t in enumerate(self.tile_index) if t not in wanted or t < 0]
        for tile in wanted:
            if tile not in held:
                self._write_tile(free.pop(), tile)
        for slot in free:  # beyond the trail's end: park out of the way
            self.tile_index[slot] = -1
            self.model.body_pos[self._tile_bodies[slot]] = [-100.0 - slot, 0.0, -50.0]
        self._first = first

    def _write_tile(self, slot: int, tile: int) -> None:
        cfg, m = self.config, self.model
        x0 = tile * cfg.tile_length_m
        Z = self.heights.tile(tile, cfg)
        base = float(Z.min()) - 0.01
        span = cfg.elevation_m
        hf = self._tile_hfields[slot]
        adr = m.hfield_adr[hf]
        m.hfield_data[adr : adr + Z.size] = np.clip((Z - base) / span, 0.0, 1.0).ravel()
        g = self.tile_geoms[slot]
        m.body_pos[self._tile_bodies[slot]] = [x0 + cfg.tile_length_m / 2, 0.0, base]
        cls = self.catalogue[self.trail.terrain_at(x0 + cfg.tile_length_m / 2)]
        m.geom_friction[g] = [self._tile_grip(tile), 0.02, 0.01]
        # one texture variant per segment: a stretch looks uniform, two stretches differ
        segment = int(self.trail.segment_index(x0 + cfg.tile_length_m / 2))
        variant = (segment * 7919 + self.seed) % cfg.texture_variants
        m.geom_matid[g] = self._materials[self._class_index[cls.name], variant]
        self.geom_labels[g] = cls.rugd_id
        self.tile_index[slot] = tile
        self.hfield_versions[hf] += 1

    # --- queries ---------------------------------------------------------------------------
    def terrain_at(self, x_m: float) -> TerrainClass:
        """The class at trail position ``x_m``."""
        return self.catalogue[self.trail.terrain_at(x_m)]

    def ground_height(self, x_m, y_m) -> np.ndarray:
        return self.heights(x_m, y_m)

    def grip_at(self, x_m: np.ndarray) -> np.ndarray:
        """Sliding friction of the ground at trail positions ``x_m`` (their tiles' `tile_friction`)."""
        tile_m = self.config.tile_length_m
        return np.array([self._tile_grip(math.floor(x / tile_m)) for x in np.asarray(x_m, float).tolist()])

    def _tile_grip(self, tile: int) -> float:
        """The friction of trail tile ``tile`` (its class at the tile's centre), computed once:
        `tile_friction` draws a generator per call, too slow for every physics substep."""
        grip = self._grip.get(tile)
        if grip is None:
            centre_m = (tile + 0.5) * self.config.tile_length_m
            grip = self._grip[tile] = tile_friction(self.terrain_at(centre_m), self.seed, tile)
        return grip

    def background_label(self) -> int:
        return RUGD_SKY


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(
        f"semloco.terrain.world.{name} moved to {_MOVED[name]}.{name}", DeprecationWarning, stacklevel=2
    )
    return getattr(importlib.import_module(_MOVED[name]), name)
