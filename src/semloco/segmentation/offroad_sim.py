"""A simulated off-road *driving* dataset, labelled with RUGD ids, written in RUGD's layout.

The paper pre-trains its segmentation network on RUGD, video from a small ground vehicle, and
then uses it on the robot's camera: a different domain. This generator plays RUGD's part in
simulation. Each scene is a fresh MuJoCo model: a ground patchwork of the catalogue's terrain
textures (plus water) around a track, and objects RUGD labels — trees, bushes, rocks, logs,
poles, fences, buildings, vehicles, signs — under a sky. A camera at vehicle height (1.0–1.6 m,
looking a few degrees down, 70° vertical field of view, unlike the A1's 0.3 m high camera)
takes views along the track; segmentation rendering gives each pixel its geom's RUGD id (sky:
the background). Output::

    OUT/RUGD_frames-with-annotations/<scene>/<scene>_<NNNNN>.png
    OUT/RUGD_annotations/<scene>/<scene>_<NNNNN>.png      (RUGD colours)
    OUT/RUGD_annotation-colormap.txt

so `semloco.segmentation.rugd.RugdDataset` reads it exactly like the real RUGD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from semloco.imageio import write_png
from semloco.terrain.catalogue import load_catalogue
from semloco.terrain.rugd import RUGD_CLASSES, RUGD_SKY, colorize_labels
from semloco.terrain.texture import TextureSpec, make_texture

RUGD = {name: i for i, (name, _) in enumerate(RUGD_CLASSES)}

# looks of the objects (pattern, palette base/dark/light, scale), our choice
OBJECT_TEXTURES: dict[str, TextureSpec] = {
    "water": TextureSpec("ripples", ((60, 90, 110), (35, 55, 75), (120, 150, 170)), 6.0),
    "bark": TextureSpec("ripples", ((90, 65, 45), (55, 40, 28), (125, 95, 70)), 10.0),
    "leaves": TextureSpec("speckle", ((55, 100, 45), (30, 65, 25), (95, 140, 70)), 8.0),
    "bush": TextureSpec("speckle", ((70, 110, 50), (40, 70, 30), (110, 150, 80)), 10.0),
    "rock": TextureSpec("stones", ((120, 118, 112), (80, 78, 74), (165, 162, 155)), 2.0),
    "wall": TextureSpec("slabs", ((170, 150, 130), (120, 105, 90), (205, 190, 170)), 3.0),
    "metal": TextureSpec("mottled", ((110, 115, 120), (70, 75, 80), (170, 175, 180)), 2.0),
    "wood": TextureSpec("ripples", ((140, 105, 70), (100, 75, 50), (175, 140, 100)), 6.0),
    "car": TextureSpec("mottled", ((150, 30, 30), (90, 20, 20), (200, 80, 80)), 1.0),
}

# ground classes drawn for the patchwork, and which can carry the track
GROUND_CLASSES = (
    "asphalt",
    "concrete",
    "gravel",
    "dirt",
    "sand",
    "mulch",
    "grass",
    "moss",
    "deep_grass",
    "rock",
)
TRACK_CLASSES = ("asphalt", "concrete", "gravel", "dirt", "sand", "mulch", "grass")


@dataclass(frozen=True)
class OffroadSimConfig:
    """Size of the generated dataset and of its images."""

    scenes: int = 30
    views_per_scene: int = 12
    width: int = 344
    height: int = 275
    """RUGD frames are 688x550; half that by default."""
    patch_m: float = 5.0
    extent_m: float = 60.0
    objects_per_scene: int = 45
    texture_px: int = 128


# objects RUGD labels, drawn with these odds; the small ones may stand closer to the track
OBJECT_KINDS = (
    "tree",
    "tree",
    "tree",
    "bush",
    "bush",
    "rock",
    "rock",
    "log",
    "pole",
    "fence",
    "building",
    "vehicle",
    "sign",
)
SMALL_OBJECTS = ("rock", "bush", "log", "pole", "sign")


def _build_scene(rng: np.random.Generator, cfg: OffroadSimConfig, catalogue):
    """A compiled scene and the RUGD id of each of its geoms (every draw from ``rng``)."""
    spec = _new_spec(rng, cfg)
    for cls in GROUND_CLASSES:
        _add_material(spec, rng, cfg, f"g_{cls}", catalogue[cls].texture, 1.0)
    for name, tex in OBJECT_TEXTURES.items():
        _add_material(spec, rng, cfg, f"o_{name}", tex, 1.0 if name not in ("wall", "water") else 2.0)
    geoms = _Geoms(spec, catalogue)
    track_width_m = _add_ground(geoms, rng, cfg)
    for _ in range(cfg.objects_per_scene):
        kind = str(rng.choice(OBJECT_KINDS))
        x, y = _spot(rng, cfg, track_width_m, 1.0 if kind in SMALL_OBJECTS else 3.0)
        yaw = rng.uniform(0, math.pi)
        _OBJECT_BUILDERS[kind](geoms, rng, x, y, yaw)
    spec.worldbody.add_camera(name="vehicle", pos=[0, 0, 1.3], fovy=70)  # moved per view
    return spec.compile(), np.array(geoms.labels, np.int32)


def _new_spec(rng: np.random.Generator, cfg: OffroadSimConfig):
    """An empty scene: render settings, a gradient sky and a sun of random direction and strength."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.modelname = "offroad_scene"
    spec.visual.global_.offwidth = max(cfg.width, 64)
    spec.visual.global_.offheight = max(cfg.height, 64)
    spec.visual.quality.shadowsize = 0
    spec.visual.map.zfar = 200.0
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.stat.extent = 5.0
    spec.stat.center = [0, 0, 0]
    top, bottom = rng.uniform(0.45, 0.75, 3), rng.uniform(0.85, 1.0, 3)
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=list(top * [0.8, 0.9, 1.0]),
        rgb2=list(bottom),
        width=64,
        height=64,
    )
    sun = rng.uniform(-0.6, 0.6, 2)
    spec.worldbody.add_light(
        pos=[0, 0, 30],
        dir=[sun[0], sun[1], -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=list(np.full(3, rng.uniform(0.5, 0.8))),
        castshadow=0,
    )
    return spec


def _add_material(
    spec, rng: np.random.Generator, cfg: OffroadSimConfig, name: str, tex: TextureSpec, repeat_m: float
) -> None:
    """A material ``name`` with a freshly drawn texture of ``tex``, repeated every ``repeat_m``."""
    import mujoco

    t = spec.add_texture(
        name=name,
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        width=cfg.texture_px,
        height=cfg.texture_px,
        nchannel=3,
    )
    t.data = make_texture(tex, int(rng.integers(2**31)), cfg.texture_px).tobytes()
    m = spec.add_material(name=name, texuniform=True, texrepeat=[1.0 / repeat_m] * 2, specular=0.05)
    m.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name


class _Geoms:
    """Adds geoms to a scene and keeps the RUGD id of each, in MuJoCo's geom order."""

    def __init__(self, spec, catalogue):
        import mujoco

        self.spec, self.catalogue = spec, catalogue
        self.labels: list[int] = []
        self.box = mujoco.mjtGeom.mjGEOM_BOX
        self.cylinder = mujoco.mjtGeom.mjGEOM_CYLINDER
        self.ellipsoid = mujoco.mjtGeom.mjGEOM_ELLIPSOID

    def add(self, label: str, **kw) -> None:
        """A geom (``kw`` as `mujoco.MjsBody.add_geom` takes them) labelled as ``label``."""
        self.spec.worldbody.add_geom(**kw)
        self.labels.append(self.catalogue[label].rugd_id if label in self.catalogue else RUGD[label])


def _add_ground(g: _Geoms, rng: np.random.Generator, cfg: OffroadSimConfig) -> float:
    """The ground patchwork and the track along +x through y = 0; returns the track's width (m)."""
    n = int(cfg.extent_m / cfg.patch_m)
    half = cfg.patch_m / 2
    for i in range(n):
        for j in range(-n // 2, n // 2):
            x, y = (i + 0.5) * cfg.patch_m - 5.0, (j + 0.5) * cfg.patch_m
            if rng.random() < 0.08:
                cls, mat = "water", "o_water"
            else:
                cls = str(rng.choice(GROUND_CLASSES))
                mat = f"g_{cls}"
            z = -0.01 - 0.002 * rng.random()  # distinct depths: no z-fighting at patch edges
            g.add(cls, type=g.box, size=[half, half, 0.01], pos=[x, y, z], material=mat)
    track = str(rng.choice(TRACK_CLASSES))
    width = rng.uniform(2.0, 4.0)
    g.add(
        track,
        type=g.box,
        size=[cfg.extent_m / 2, width / 2, 0.01],
        pos=[cfg.extent_m / 2 - 5, 0, 0.0],
        material=f"g_{track}",
    )
    return width


def _spot(
    rng: np.random.Generator, cfg: OffroadSimConfig, track_width_m: float, min_off: float
) -> tuple[float, float]:
    """A random place at least ``min_off`` (m) beside the track."""
    x = rng.uniform(-3.0, cfg.extent_m - 5.0)
    side = rng.choice([-1.0, 1.0])
    return x, side * rng.uniform(track_width_m / 2 + min_off, cfg.extent_m / 3)


def _tree(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    h, r = rng.uniform(3, 9), rng.uniform(0.1, 0.3)
    g.add("tree", type=g.cylinder, size=[r, h / 2, 0], pos=[x, y, h / 2], material="o_bark")
    c = rng.uniform(1.0, 2.5)
    g.add("tree", type=g.ellipsoid, size=[c, c, c * rng.uniform(1, 1.8)], pos=[x, y, h], material="o_leaves")


def _bush(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    r = rng.uniform(0.4, 1.2)
    g.add(
        "bush",
        type=g.ellipsoid,
        size=[r, r * rng.uniform(0.7, 1.3), r * 0.7],
        pos=[x, y, r * 0.4],
        material="o_bush",
    )


def _rock(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    r = rng.uniform(0.2, 1.0)
    g.add(
        "rock",
        type=g.ellipsoid,
        size=[r, r * rng.uniform(0.6, 1.2), r * 0.6],
        pos=[x, y, 0.1],
        material="o_rock",
    )


def _log(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    r, ln = rng.uniform(0.1, 0.3), rng.uniform(1.5, 4)
    g.add(
        "log",
        type=g.cylinder,
        size=[r, ln / 2, 0],
        pos=[x, y, r],
        quat=_quat(yaw, math.pi / 2),
        material="o_wood",
    )


def _pole(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    h = rng.uniform(3, 7)
    g.add("pole", type=g.cylinder, size=[0.08, h / 2, 0], pos=[x, y, h / 2], material="o_metal")


def _sign(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    g.add("pole", type=g.cylinder, size=[0.04, 0.8, 0], pos=[x, y, 0.8], material="o_metal")
    g.add(
        "sign",
        type=g.box,
        size=[0.02, 0.4, 0.3],
        pos=[x, y, 1.8],
        quat=_quat(yaw, 0),
        rgba=[*rng.uniform(0.3, 1.0, 3), 1],
    )


def _fence(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    ln = rng.uniform(4, 12)
    c, s = math.cos(yaw), math.sin(yaw)
    g.add(
        "fence",
        type=g.box,
        size=[ln / 2, 0.03, 0.05],
        pos=[x, y, 1.0],
        quat=_quat(yaw, 0),
        material="o_wood",
    )
    for k in np.linspace(-ln / 2, ln / 2, max(2, int(ln / 2) + 1)):
        g.add(
            "fence",
            type=g.box,
            size=[0.05, 0.05, 0.6],
            pos=[x + k * c, y + k * s, 0.6],
            material="o_wood",
        )


def _building(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    sx, sy, sz = rng.uniform(3, 8), rng.uniform(3, 8), rng.uniform(2.5, 7)
    g.add(
        "building",
        type=g.box,
        size=[sx / 2, sy / 2, sz / 2],
        pos=[x, y * 1.5, sz / 2],
        quat=_quat(yaw, 0),
        material="o_wall",
    )


def _vehicle(g: _Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    g.add(
        "vehicle",
        type=g.box,
        size=[2.0, 0.9, 0.7],
        pos=[x, y, 0.75],
        quat=_quat(yaw, 0),
        material="o_car",
    )


_OBJECT_BUILDERS = {
    "tree": _tree,
    "bush": _bush,
    "rock": _rock,
    "log": _log,
    "pole": _pole,
    "sign": _sign,
    "fence": _fence,
    "building": _building,
    "vehicle": _vehicle,
}


def _quat(yaw: float, pitch: float) -> list[float]:
    """Quaternion (w, x, y, z) of a yaw about z then a pitch about the new y."""
    cy, sy, cp, sp = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    return [cy * cp, -sy * sp, cy * sp, sy * cp]


def _camera_quat(yaw: float, pitch_down: float) -> np.ndarray:
    """MuJoCo camera orientation looking along heading ``yaw``, tilted ``pitch_down`` below level."""
    fwd = np.array(
        [math.cos(yaw) * math.cos(pitch_down), math.sin(yaw) * math.cos(pitch_down), -math.sin(pitch_down)]
    )
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    up = np.cross(fwd, left)
    # camera frame: x right, y up, z backwards
    R = np.stack([-left, up, -fwd], axis=1)
    q = np.zeros(4)
    import mujoco

    mujoco.mju_mat2Quat(q, R.reshape(-1))
    return q


def generate_offroad_dataset(
    out: Path | str, config: OffroadSimConfig | None = None, seed: int = 0, progress: bool = True
) -> dict:
    """Render ``config.scenes × config.views_per_scene`` labelled frames into ``out`` (RUGD
    layout); existing scene folders that are complete are kept (resumable). Returns counts."""
    import mujoco
    from tqdm import tqdm

    from semloco.sensors.camera import MujocoCamera

    cfg = config or OffroadSimConfig()
    out = Path(out)
    frames_dir, ann_dir = out / "RUGD_frames-with-annotations", out / "RUGD_annotations"
    out.mkdir(parents=True, exist_ok=True)
    (out / "RUGD_annotation-colormap.txt").write_text(
        "".join(f"{i} {name} {r} {g} {b}\n" for i, (name, (r, g, b)) in enumerate(RUGD_CLASSES))
    )
    catalogue = load_catalogue()
    counts = np.zeros(len(RUGD_CLASSES), np.int64)
    written = 0
    bar = tqdm(total=cfg.scenes * cfg.views_per_scene, unit="frame", desc="offroad-sim", disable=not progress)
    for s in range(cfg.scenes):
        scene = f"sim-{seed:03d}-{s:03d}"
        last = ann_dir / scene / f"{scene}_{cfg.views_per_scene - 1:05d}.png"
        if last.exists():
            bar.update(cfg.views_per_scene)
            continue
        rng = np.random.default_rng([seed, s])
        model, labels = _build_scene(rng, cfg, catalogue)
        data = mujoco.MjData(model)
        cam = MujocoCamera(
            model, data, "vehicle", cfg.width, cfg.height, geom_labels=labels, background_label=RUGD_SKY
        )
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "vehicle")
        try:
            for v in range(cfg.views_per_scene):
                x = rng.uniform(-2.0, cfg.extent_m * 0.6)
                model.cam_pos[cam_id] = [x, rng.uniform(-1.0, 1.0), rng.uniform(1.0, 1.6)]
                model.cam_quat[cam_id] = _camera_quat(
                    rng.uniform(-0.5, 0.5), math.radians(rng.uniform(3, 14))
                )
                model.cam_fovy[cam_id] = 70.0
                mujoco.mj_forward(model, data)
                frame = cam.read(labels=True)
                ids = frame.labels.astype(np.uint8)
                counts += np.bincount(ids.reshape(-1), minlength=len(RUGD_CLASSES))
                name = f"{scene}_{v:05d}.png"
                write_png(frames_dir / scene / name, frame.rgb)
                write_png(ann_dir / scene / name, colorize_labels(ids))
                written += 1
                bar.update(1)
        finally:
            cam.close()
    bar.close()
    total = counts.sum()
    return {
        "out": str(out),
        "frames_written": written,
        "scenes": cfg.scenes,
        "class_share": {RUGD_CLASSES[i][0]: round(float(c / total), 4) for i, c in enumerate(counts) if c}
        if total
        else {},
    }
