"""A simulated off-road *driving* dataset, labelled with RUGD ids, written in RUGD's layout.

The paper pre-trains its segmentation network on RUGD, video from a small ground vehicle, and
then uses it on the robot's camera: a different domain. This generator plays RUGD's part in
simulation. Each scene is a fresh MuJoCo model: a ground patchwork of the catalogue's terrain
textures (plus water) around a track, and objects RUGD labels — trees, bushes, rocks, logs,
poles, fences, buildings, vehicles, signs — under a sky. A camera at vehicle height (1.0–1.6 m,
looking a few degrees down, 70° vertical field of view, unlike the A1's 0.3 m high camera)
takes views along the track; segmentation rendering gives each pixel its geom's RUGD id (sky:
the background). ``OffroadSimConfig.looks`` draws each scene's light, sky, haze, ground moods
and camera imaging from a range of `semloco.envs.looks` (``"train"`` for pre-training,
``"heldout"`` to score on looks never trained on); ``"plain"`` keeps the dataset's own simple
sky and sun. A scene's layout is the same under every look. Output::

    OUT/RUGD_frames-with-annotations/<scene>/<scene>_<NNNNN>.png
    OUT/RUGD_annotations/<scene>/<scene>_<NNNNN>.png      (RUGD colours)
    OUT/RUGD_annotation-colormap.txt
    OUT/offroad_sim.json                                  (the config, seed and looks key)

so `semloco.segmentation.rugd.RugdDataset` reads it exactly like the real RUGD.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from semloco.envs.looks import LOOKS, check_looks, load_look_ranges, looks_key, sample_look
from semloco.imageio import write_png
from semloco.segmentation.offroad_objects import OBJECT_BUILDERS, OBJECT_KINDS, SMALL_OBJECTS, Geoms
from semloco.sensors.imaging import CameraImaging
from semloco.terrain.appearance import WorldLook
from semloco.terrain.catalogue import load_catalogue
from semloco.terrain.rugd import RUGD_CLASSES, RUGD_SKY, colorize_labels
from semloco.terrain.texture import TextureSpec, make_texture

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
    looks: str = "plain"
    """Range of looks each scene draws from (`semloco.envs.looks.LOOKS`)."""

    def __post_init__(self):
        check_looks(self.looks)


def _build_scene(rng: np.random.Generator, cfg: OffroadSimConfig, catalogue, look: WorldLook | None):
    """A compiled scene and the RUGD id of each of its geoms (every draw of its layout from
    ``rng``; the ground's moods and hues as ``look`` says, None: plain)."""
    spec = _new_spec(rng, cfg, look)
    for i, cls in enumerate(GROUND_CLASSES):
        mood = "fresh" if look is None else look.mood_of_variant(i)  # moods: a per-scene permutation
        hue = 0.0 if look is None else look.hue_of_class(i)
        _add_material(spec, rng, cfg, f"g_{cls}", catalogue[cls].texture, 1.0, mood, hue)
    for name, tex in OBJECT_TEXTURES.items():
        _add_material(spec, rng, cfg, f"o_{name}", tex, 1.0 if name not in ("wall", "water") else 2.0)
    geoms = Geoms(spec, catalogue)
    track_width_m = _add_ground(geoms, rng, cfg)
    for _ in range(cfg.objects_per_scene):
        kind = str(rng.choice(OBJECT_KINDS))
        x, y = _spot(rng, cfg, track_width_m, 1.0 if kind in SMALL_OBJECTS else 3.0)
        yaw = rng.uniform(0, math.pi)
        OBJECT_BUILDERS[kind](geoms, rng, x, y, yaw)
    spec.worldbody.add_camera(name="vehicle", pos=[0, 0, 1.3], fovy=70)  # moved per view
    return spec.compile(), np.array(geoms.labels, np.int32)


def _new_spec(rng: np.random.Generator, cfg: OffroadSimConfig, look: WorldLook | None):
    """An empty scene: render settings and the look's sky and sun, or (plain) a gradient sky and
    a sun of random direction and strength. The plain draws are made under every look, so the
    scene's layout that follows is the same."""
    import mujoco

    from semloco.terrain.lighting import add_sky, add_static_lights

    spec = mujoco.MjSpec()
    spec.modelname = "offroad_scene"
    spec.visual.global_.offwidth = max(cfg.width, 64)
    spec.visual.global_.offheight = max(cfg.height, 64)
    spec.visual.quality.shadowsize = 0
    spec.visual.map.zfar = 200.0
    spec.stat.extent = 5.0
    spec.stat.center = [0, 0, 0]
    top, bottom = rng.uniform(0.45, 0.75, 3), rng.uniform(0.85, 1.0, 3)
    sun, strength = rng.uniform(-0.6, 0.6, 2), rng.uniform(0.5, 0.8)
    if look is not None:
        add_sky(spec, look)
        add_static_lights(spec, look)
        return spec
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=list(top * [0.8, 0.9, 1.0]),
        rgb2=list(bottom),
        width=64,
        height=64,
    )
    spec.worldbody.add_light(
        pos=[0, 0, 30],
        dir=[sun[0], sun[1], -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=list(np.full(3, strength)),
        castshadow=0,
    )
    return spec


def _add_material(
    spec,
    rng: np.random.Generator,
    cfg: OffroadSimConfig,
    name: str,
    tex: TextureSpec,
    repeat_m: float,
    mood: str = "fresh",
    hue_deg: float = 0.0,
) -> None:
    """A material ``name`` with a freshly drawn texture of ``tex`` in ``mood``, its hue turned by
    ``hue_deg``, repeated every ``repeat_m``."""
    import mujoco

    t = spec.add_texture(
        name=name,
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        width=cfg.texture_px,
        height=cfg.texture_px,
        nchannel=3,
    )
    t.data = make_texture(tex, int(rng.integers(2**31)), cfg.texture_px, mood, hue_deg).tobytes()
    wet = mood == "wet"  # wet ground shines, as in the terrain worlds
    m = spec.add_material(
        name=name, texuniform=True, texrepeat=[1.0 / repeat_m] * 2,
        specular=0.35 if wet else 0.05, shininess=0.7 if wet else 0.5,
    )  # fmt: skip
    m.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name


def _add_ground(g: Geoms, rng: np.random.Generator, cfg: OffroadSimConfig) -> float:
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


VEHICLE_CAMERA_HEIGHT_M = 1.3
VEHICLE_FOVY_DEG = 70.0


def _vehicle_look(looks, rng: np.random.Generator) -> tuple[WorldLook, CameraImaging]:
    """A scene's look from the range ``looks``, and its camera's imaging at the vehicle's
    camera geometry (its frames are stills: a camera at rest, its exposure settled)."""
    look, imaging = sample_look(looks, rng)
    geometry = replace(imaging, camera_height_m=VEHICLE_CAMERA_HEIGHT_M, fovy_deg=VEHICLE_FOVY_DEG)
    return look, CameraImaging(geometry, np.random.default_rng(rng.integers(2**63)))


def _write_meta(path: Path, cfg: OffroadSimConfig, seed: int) -> None:
    """What made the folder: the config, the seed and the looks' key. A folder begun under
    settings that change its frames is refused rather than mixed (more scenes may be added)."""
    meta = {"format": "semloco-offroad-sim", "config": asdict(cfg), "seed": seed}
    meta["looks"] = looks_key(cfg.looks)
    if path.exists():
        old = json.loads(path.read_text())
        same = {**old, "config": {**old.get("config", {}), "scenes": cfg.scenes}} == meta
        if not same:
            raise ValueError(
                f"{path.parent} was begun with other settings ({old}); choose another --out or delete it"
            )
    path.write_text(json.dumps(meta, indent=1) + "\n")


def offroad_looks(root: Path | str) -> str:
    """The range of looks a generated folder was drawn from (``"plain"`` for folders without
    ``offroad_sim.json``: real RUGD, or one generated before the looks)."""
    meta = Path(root) / "offroad_sim.json"
    if not meta.exists():
        return "plain"
    return str(json.loads(meta.read_text())["config"].get("looks", "plain"))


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
    looks = None if cfg.looks == "plain" else load_look_ranges()[cfg.looks]
    _write_meta(out / "offroad_sim.json", cfg, seed)
    counts = np.zeros(len(RUGD_CLASSES), np.int64)
    written = 0
    bar = tqdm(total=cfg.scenes * cfg.views_per_scene, unit="frame", desc="offroad-sim", disable=not progress)
    for s in range(cfg.scenes):
        scene = f"sim-{seed:03d}-{s:03d}"
        last = ann_dir / scene / f"{scene}_{cfg.views_per_scene - 1:05d}.png"
        if last.exists():
            bar.update(cfg.views_per_scene)
            continue
        look, imaging = None, None
        if looks is not None:  # a stream of its own: the layout's draws are the same under every look
            look_rng = np.random.default_rng([seed, s, 0x100C5, LOOKS.index(cfg.looks)])
            look, imaging = _vehicle_look(looks, look_rng)
        rng = np.random.default_rng([seed, s])
        model, labels = _build_scene(rng, cfg, catalogue, look)
        data = mujoco.MjData(model)
        cam = MujocoCamera(
            model, data, "vehicle", cfg.width, cfg.height, geom_labels=labels, background_label=RUGD_SKY,
            fog=look is not None,
        )  # fmt: skip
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
                rgb = frame.rgb if imaging is None else imaging.still(frame.rgb)
                ids = frame.labels.astype(np.uint8)
                counts += np.bincount(ids.reshape(-1), minlength=len(RUGD_CLASSES))
                name = f"{scene}_{v:05d}.png"
                write_png(frames_dir / scene / name, rgb)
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
