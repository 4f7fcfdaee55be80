"""`TiledWorld`: an A1 on semantic terrain, built once and streamed as height-field tiles.

The ground is a window of height-field *tiles* that moves with the robot: when it crosses a
tile edge, the tiles that fell out of the window are rewritten as the ones that came into it
(heights, friction, texture, label). A step therefore costs the same on a 20 m course and on
the 450 m test trail, on a small field and on a large one, and a reset only rewrites the
window. How the ground is cut into tiles is its layout's (`semloco.terrain.layouts`: a
trail's strip or a field's squares); everything MuJoCo is here, and every query takes a
point (x, y).

Terrain feel (see `semloco.terrain.catalogue.TerrainClass`):

- grip per tile geom (friction; the tiles' contact priority is above the foot's, so the class's
  friction is the one a foot contact uses), lower on seeded patches where the class has a
  ``friction_spread`` (`semloco.terrain.heights.tile_friction`); one stiff contact softness for
  all classes (`HFIELD_SOLIMP` says why);
- bumps from a continuous height function of world (x, y): a sum of seeded random
  sinusoids at the class's wavelength, peaked for stony classes, blended to zero over
  ``BLEND_M`` at class boundaries so neighbouring tiles always meet; bumps must be coarse
  enough for the height field's samples (`semloco.terrain.heights.check_resolved`);
- `semloco.terrain.drag.LayerDrag` on the world's `TiledWorld.layers`: vegetation and mud
  resist a foot moving through their layer, in proportion to the square of its depth in the
  layer and its speed, applied before every physics substep; a foot swung above the layer
  escapes it, which is what makes swing height matter.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from semloco.robot import a1
from semloco.robot.a1 import GROUND_PRIORITY
from semloco.robot.model_check import load_robot_spec
from semloco.terrain.appearance import WorldLook
from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.drag import LayerGrid
from semloco.terrain.field import FieldSpec
from semloco.terrain.foot_ground import FootGround, add_plates
from semloco.terrain.layouts import PARKED_Z_M, FieldLayout, FieldWorldConfig, TrailLayout, WorldConfig
from semloco.terrain.lighting import add_lights, add_sky, paint_materials
from semloco.terrain.rugd import RUGD_SKY, RUGD_TREE, RUGD_VOID
from semloco.terrain.scenery import TreeLine, add_trees
from semloco.terrain.seams import SeamPatches, add_patches
from semloco.terrain.texture import TextureSpec, make_texture
from semloco.terrain.trail import TrailSpec

HFIELD_SOLREF = (0.02, 1.0)
HFIELD_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""Contact softness of every tile: MuJoCo's stiff default. Softer height-field contacts pull
the 2 cm foot sphere into the field's prisms, where their vertical walls squeeze it with
hundreds of newtons (horizontal normals) and hold it at lift-off; on gravel at 0.95 m/s that
took falls from 1 to 10 per 80 m. Soft ground is felt through `LayerDrag` instead."""

Layout = TrailLayout | FieldLayout


def texture_seed(terrain_seed: int, class_index: int, variant: int) -> int:
    """The seed of one class texture of a world: distinct for every (terrain seed, class of the
    trail, variant) within `MAX_CLASSES` and `MAX_TEXTURE_VARIANTS`, so worlds of different
    terrain seeds never share a texture (`semloco.terrain.seeds`)."""
    return terrain_seed * 1000 + class_index * 10 + variant


@lru_cache(maxsize=128)
def _texture(spec: TextureSpec, seed: int, size: int, mood: str = "fresh", hue_deg: float = 0.0) -> bytes:
    return make_texture(spec, seed, size, mood, hue_deg).tobytes()


def add_view(spec: mujoco.MjSpec, model_name: str, look: WorldLook | None = None) -> None:
    """Name, lighting, render limits, sky and the chase camera of a terrain world's model
    (``look``: `semloco.terrain.appearance`; None, the plain look)."""
    spec.modelname = model_name
    # parked tiles sit far away; keep the model's extent robot-sized, else the near clip
    # plane (a fraction of the extent) would cut the ground just in front of the camera
    spec.stat.extent = 1.0
    spec.visual.map.znear = 0.02
    spec.visual.map.zfar = 40.0
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    add_sky(spec, look)
    add_lights(spec, look, a1.TRUNK_BODY)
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


def paint_class_textures(m: mujoco.MjModel, classes, seed: int, cfg, look: WorldLook | None = None) -> None:
    """Write the textures of `add_class_materials` into a compiled model (``texture_seed``),
    each variant in its mood and each class's hue turned as ``look`` says (None: plain)."""
    size = cfg.texture_size_px
    for ci, cls in enumerate(classes):
        for v in range(cfg.texture_variants):
            tex = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TEXTURE, f"{cls.name}_{v}")
            adr = m.tex_adr[tex]
            mood = "fresh" if look is None else look.mood_of_variant(v)
            hue = 0.0 if look is None else look.hue_of_class(ci)
            pixels = _texture(cls.texture, texture_seed(seed, ci, v), size, mood, hue)
            m.tex_data[adr : adr + len(pixels)] = np.frombuffer(pixels, np.uint8)


def _ids(m: mujoco.MjModel, kind: mujoco.mjtObj, slots: int) -> np.ndarray:
    """The ids of the tile slots' objects of one kind (named ``tile0`` … ``tile{slots - 1}``)."""
    return np.array([mujoco.mj_name2id(m, kind, f"tile{k}") for k in range(slots)])


class TiledWorld:
    """The A1 on streamed terrain: the MuJoCo model, tile bookkeeping and terrain queries.

    Parameters
    ----------
    layout : how the trail or field is cut into tiles (`semloco.terrain.layouts`); it holds
        the catalogue and the terrain seed, which seeds the bumps, the texture images
        (`texture_seed`), the grip patches and which variant each stretch or region shows,
        so the same layout builds the same world (`semloco.terrain.seeds` says which seeds
        each use takes).
    model_path : A1 MJCF (default: the shipped one).
    textures : paint the class textures now (False: the model's textures stay black until
        `paint_textures`; generating them is most of the build, and physics never reads them).
    look : how the world looks to a camera (`semloco.terrain.appearance.WorldLook`: sun, sky,
        haze, shadows, texture moods); None, the plain look. Physics is the same under every look.

    Attributes
    ----------
    layout : the layout the world was built from.
    model : the compiled MuJoCo model (robot and tiles).
    tile_geoms, tile_bodies, tile_hfields : each tile slot's geom, body and height-field ids
        (the camera culls the geoms out of sight).
    tile_keys : the layout's tile each slot holds (None: parked).
    layers : the vegetation / mud layer over the ground, for `semloco.terrain.drag.LayerDrag`.
    hfield_versions : per height field, bumped on every rewrite (the renderer re-uploads it).
    geom_labels : geom id → RUGD label, for segmentation images (robot: void, sky: background).
    foot_ground : the feet's plates (a ``before_substep`` callback), or None where the feet
        collide with the height field.
    """

    def __init__(
        self, layout: Layout, model_path: Path | str | None = None, textures: bool = True,
        look: WorldLook | None = None,
    ):  # fmt: skip
        self.layout, self.look = layout, look
        self.catalogue, self.seed, self.classes = layout.catalogue, layout.seed, layout.classes
        self._class_index = {c.name: i for i, c in enumerate(self.classes)}
        self.model = m = self._build(model_path)
        self.tile_geoms = _ids(m, mujoco.mjtObj.mjOBJ_GEOM, layout.slots)
        self.tile_bodies = _ids(m, mujoco.mjtObj.mjOBJ_BODY, layout.slots)
        self.tile_hfields = _ids(m, mujoco.mjtObj.mjOBJ_HFIELD, layout.slots)
        variants = range(layout.config.texture_variants)
        self._materials = np.array(
            [[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MATERIAL, f"{c.name}_{v}") for v in variants]
             for c in self.classes]
        )  # fmt: skip
        self.textures_painted = False
        if textures:
            self.paint_textures()
        self.tile_keys: list = [None] * layout.slots
        """The layout's tile each slot holds (None: parked)."""
        self._window = None
        self._grip: dict = {}  # tile key → its sliding friction (`grip_at`)
        plates = layout.foot_contact == "surface"
        self.foot_ground = FootGround(layout.heights.tables(), m) if plates else None
        self.hfield_versions = np.zeros(m.nhfield, dtype=np.int64)
        self.geom_labels = np.full(m.ngeom, RUGD_VOID, dtype=np.int32)
        self.layers: LayerGrid = layout.layers()
        """The vegetation / mud layer over the ground, for `semloco.terrain.drag.LayerDrag`."""
        self.trees: TreeLine | None = None
        """The trees beside a trail (`semloco.terrain.scenery`); None: none."""
        if self._has_trees():
            half = layout.config.width_m / 2
            self.trees = TreeLine(m, self.seed, self.look, half, self.ground_height)
            self.geom_labels[self.trees.geoms] = RUGD_TREE
        self.seams: SeamPatches | None = None
        """Patches along the seams between classes (`semloco.terrain.seams`); None: hard seams."""
        if self._has_seams():
            self.seams = SeamPatches(m, self.seed, self.look.seam_patches_per_m, self.ground_height)
        self.reset(*layout.start_xy_m)

    @classmethod
    def of_trail(
        cls, trail: TrailSpec, catalogue: dict[str, TerrainClass], seed: int = 0,
        config: WorldConfig | None = None, model_path: Path | str | None = None, textures: bool = True,
        look: WorldLook | None = None,
    ) -> TiledWorld:  # fmt: skip
        """The world of a trail (`TrailLayout`)."""
        return cls(TrailLayout(trail, catalogue, seed, config), model_path, textures, look)

    @classmethod
    def of_field(
        cls, field: FieldSpec, catalogue: dict[str, TerrainClass], seed: int = 0,
        config: FieldWorldConfig | None = None, model_path: Path | str | None = None, textures: bool = True,
        look: WorldLook | None = None,
    ) -> TiledWorld:  # fmt: skip
        """The world of a field (`FieldLayout`)."""
        return cls(FieldLayout(field, catalogue, seed, config), model_path, textures, look)

    def _build(self, model_path) -> mujoco.MjModel:
        layout = self.layout
        spec = load_robot_spec(model_path)
        add_view(spec, layout.model_name, self.look)
        add_class_materials(spec, self.classes, layout.config)
        for k in range(layout.slots):
            add_tile(
                spec, f"tile{k}", layout.tile_half_size_m, layout.tile_samples,
                (-100.0 - k, 0.0, layout.unplaced_z_m), f"{self.classes[0].name}_0", layout.contact_bits,
            )  # fmt: skip
        if layout.foot_contact == "surface":
            add_plates(spec, self.classes[0].friction, HFIELD_SOLREF, HFIELD_SOLIMP)
        if self._has_trees():
            add_trees(spec)
        if self._has_seams():
            add_patches(spec, f"{self.classes[0].name}_0")
        return spec.compile()

    def _has_seams(self) -> bool:
        return self.look is not None and self.look.seam_patches_per_m > 0

    def _has_trees(self) -> bool:
        """Trees stand beside trails under a look that has them (a field has no edge)."""
        look = self.look
        return look is not None and look.trees_per_10m > 0 and isinstance(self.layout, TrailLayout)

    def paint_textures(self) -> None:
        """Write the class textures into the model (once; before a renderer uploads them)."""
        if not self.textures_painted:
            paint_class_textures(self.model, self.classes, self.seed, self.layout.config, self.look)
            paint_materials(self.model, self._materials, self.look)
            self.textures_painted = True

    # --- streaming ----------------------------------------------------------------------------
    def reset(self, x_m: float, y_m: float) -> None:
        """Lay out the window of tiles around the point (x, y)."""
        self.tile_keys = [None] * self.layout.slots
        self._place(self.layout.window(x_m, y_m), (x_m, y_m))
        if self.trees is not None:
            self.trees.update(x_m)

    def update(self, x_m: float, y_m: float) -> bool:
        """Recycle tiles so the window stays around (x, y); True when any tile changed."""
        if self.trees is not None:
            self.trees.update(x_m)
        window = self.layout.window(x_m, y_m)
        if window == self._window:
            return False
        self._place(window, (x_m, y_m))
        return True

    def _place(self, window, near_xy: tuple[float, float]) -> None:
        wanted = self.layout.window_tiles(window)
        keep = set(wanted)
        held = set(self.tile_keys)
        free = [s for s, key in enumerate(self.tile_keys) if key not in keep]
        for key in wanted:
            if key not in held:
                self._write_tile(free.pop(), key)
        for slot in free:  # beyond the ground's edge: park out of the way
            self.tile_keys[slot] = None
            self.model.body_pos[self.tile_bodies[slot]] = [-100.0 - slot, 0.0, PARKED_Z_M]
        self._window = window
        if self.seams is not None:
            materials = {key: self._tile_material(key) for key in wanted}
            labels = {key: self._tile_label(key) for key in wanted}
            seams = self.layout.seams(wanted)
            self.geom_labels[self.seams.geoms] = self.seams.place(seams, materials, labels, near_xy)
        if self.foot_ground is not None and wanted:  # far beyond a field: no tiles, the grip stays
            grips = np.array([self._tile_grip(key) for key in wanted])
            self.foot_ground.set_grip(self.layout.grip_grid(wanted, grips))

    def _write_tile(self, slot: int, key) -> None:
        layout, m = self.layout, self.model
        Z = layout.tile_heights(key)
        base = float(Z.min()) - 0.01
        hf = self.tile_hfields[slot]
        adr = m.hfield_adr[hf]
        m.hfield_data[adr : adr + Z.size] = np.clip((Z - base) / layout.config.elevation_m, 0.0, 1.0).ravel()
        x, y = layout.tile_centre(key)
        m.body_pos[self.tile_bodies[slot]] = [x, y, base]
        g = self.tile_geoms[slot]
        m.geom_friction[g] = [self._tile_grip(key), 0.02, 0.01]
        m.geom_matid[g] = self._tile_material(key)
        self.geom_labels[g] = self._tile_label(key)
        self.tile_keys[slot] = key
        self.hfield_versions[hf] += 1

    def _tile_material(self, key) -> int:
        """The material a tile is drawn with: its class's, in the variant its look number picks."""
        name, look = self.layout.tile_look(key)
        variant = (look * 7919 + self.seed) % self.layout.config.texture_variants
        return int(self._materials[self._class_index[name], variant])

    def _tile_label(self, key) -> int:
        """The RUGD id of a tile's class."""
        return self.catalogue[self.layout.tile_look(key)[0]].rugd_id

    # --- queries ---------------------------------------------------------------------------
    def terrain_at(self, x_m: float, y_m: float) -> TerrainClass:
        """The class at the point (x, y)."""
        return self.catalogue[self.layout.terrain_at(x_m, y_m)]

    def ground_height(self, x_m, y_m) -> np.ndarray:
        """Ground height (m) at points (x, y) (any matching shapes)."""
        return self.layout.heights(x_m, y_m)

    def stand_height_m(self, x_m: float, y_m: float) -> float:
        """The highest ground under a robot placed at (x, y) (`layouts` say where they probe)."""
        return float(self.ground_height(*self.layout.stand_probe(x_m, y_m)).max())

    def grip_at(self, x_m, y_m) -> np.ndarray:
        """Sliding friction of the ground at points (x, y) (their tiles')."""
        x, y = np.broadcast_arrays(np.asarray(x_m, float), np.asarray(y_m, float))
        tile = self.layout.grip_tile
        return np.array(
            [self._tile_grip(tile(a, b)) for a, b in zip(x.ravel().tolist(), y.ravel().tolist(), strict=True)]
        )

    def _tile_grip(self, key) -> float:
        """A tile's friction, computed once: `tile_friction` draws a generator per call, too slow
        for every physics substep."""
        grip = self._grip.get(key)
        if grip is None:
            grip = self._grip[key] = self.layout.tile_grip(key)
        return grip

    def background_label(self) -> int:
        return RUGD_SKY
