"""Ranges of looks (``envs/appearance.toml``) and the look a world is drawn with.

``EnvConfig.looks`` names a range: ``"plain"`` (the one look of every result made before the
ranges: no draw at all), ``"train"`` or ``"heldout"``. A world's look is drawn once, from its
terrain seed, so a terrain seed and a range fix the images as they fix the bumps; the draw
gives the scene's look (`semloco.terrain.appearance.WorldLook`) and the camera's imaging
(`semloco.sensors.imaging.ImagingConfig`). The held-out range is disjoint from the training
range in every setting but those the file lists as shared (`load_look_ranges` checks it).
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from semloco.resources import data_path
from semloco.sensors.imaging import ImagingConfig
from semloco.terrain.appearance import WorldLook
from semloco.terrain.texture import MOODS

LOOKS = ("plain", "train", "heldout")
"""The ranges of looks an env may be built with (``plain``: no range, today's single look)."""
DRAWN_RANGES = LOOKS[1:]
SCENE_KEYS = (*(f.name for f in fields(WorldLook) if f.type == "float"), "hue_shift_deg")
"""The scene's drawn settings: `WorldLook`'s numbers, and the per-class hue turn."""
CAMERA_GEOMETRY = ("camera_height_m", "fovy_deg")
"""`ImagingConfig` fields that are the camera's own, not drawn (the env sets them)."""
CAMERA_KEYS = tuple(f.name for f in fields(ImagingConfig) if f.name not in CAMERA_GEOMETRY)
CATEGORY_KEYS = ("moods",)
HUE_DRAWS = 16
"""Hue turns drawn per world (classes take them by index, cycling)."""

Intervals = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class LookRange:
    """One range of looks: per continuous setting a union of intervals, the moods, and whether
    its worlds draw MuJoCo's shadow maps (the file's ``[render]``, the same for every range)."""

    name: str
    intervals: dict[str, Intervals]
    moods: tuple[str, ...]
    shadow_maps: bool = False

    def value(self, key: str, rng: np.random.Generator) -> float:
        """A draw of ``key``: an interval in proportion to its width, then uniform inside it."""
        spans = self.intervals[key]
        widths = np.array([hi - lo for lo, hi in spans])
        k = rng.choice(len(spans), p=widths / widths.sum()) if widths.sum() > 0 else 0
        lo, hi = spans[k]
        return float(rng.uniform(lo, hi))


def default_appearance_path() -> Path:
    return data_path("envs") / "appearance.toml"


def _intervals(path: Path, table: str, key: str, value) -> Intervals:
    where = f"{path}: [{table}] {key}"
    if not isinstance(value, list) or not value:
        raise ValueError(f"{where} must be a list of [low, high] intervals, got {value!r}")
    spans = []
    for span in value:
        if not (isinstance(span, list) and len(span) == 2 and all(isinstance(v, int | float) for v in span)):
            raise ValueError(f"{where}: an interval is [low, high], got {span!r}")
        lo, hi = float(span[0]), float(span[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"{where}: interval {span!r} needs finite low ≤ high")
        spans.append((lo, hi))
    return tuple(spans)


def _look_range(path: Path, table: str, data: dict, shadow_maps: bool) -> LookRange:
    expected = {*SCENE_KEYS, *CAMERA_KEYS, *CATEGORY_KEYS}
    missing, unknown = sorted(expected - set(data)), sorted(set(data) - expected)
    if missing or unknown:
        raise ValueError(f"{path}: [{table}] lacks {missing} / has unknown keys {unknown}")
    moods = data["moods"]
    if not (isinstance(moods, list) and moods and set(moods) <= set(MOODS)):
        raise ValueError(f"{path}: [{table}] moods must name some of {sorted(MOODS)}, got {moods!r}")
    spans = {k: _intervals(path, table, k, data[k]) for k in (*SCENE_KEYS, *CAMERA_KEYS)}
    return LookRange(table, spans, tuple(moods), shadow_maps)


def _check_disjoint(path: Path, train: LookRange, heldout: LookRange, shared: set[str]) -> None:
    for key in (*SCENE_KEYS, *CAMERA_KEYS):
        if key in shared:
            continue
        for lo, hi in heldout.intervals[key]:
            for tlo, thi in train.intervals[key]:
                if lo < thi and tlo < hi:
                    raise ValueError(
                        f"{path}: held-out {key} [{lo:g}, {hi:g}] overlaps training [{tlo:g}, {thi:g}]: "
                        "held-out looks must differ from every training look (or share the key in [shared])"
                    )
    common = sorted(set(train.moods) & set(heldout.moods))
    if common and "moods" not in shared:
        raise ValueError(f"{path}: moods {common} are in both the training and the held-out range")


def load_look_ranges(path: Path | str | None = None) -> dict[str, LookRange]:
    """The ``train`` and ``heldout`` ranges of an appearance file (None: the shipped one).

    Raises
    ------
    ValueError
        The file cannot be read, a range lacks a setting or has an unknown one, an interval is
        malformed, or a held-out setting meets its training range.
    """
    path = Path(path) if path is not None else default_appearance_path()
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"cannot read the appearance ranges {path}: {err}") from err
    unknown = sorted(set(data) - {*DRAWN_RANGES, "shared", "render"})
    if unknown or not set(DRAWN_RANGES) <= set(data):
        raise ValueError(
            f"{path}: needs tables {list(DRAWN_RANGES)} (optionally [shared], [render]), got {sorted(data)}"
        )
    render = data.get("render", {})
    if set(render) - {"shadow_maps"} or not isinstance(render.get("shadow_maps", False), bool):
        raise ValueError(f"{path}: [render] takes shadow_maps = true|false only, got {render!r}")
    shared = set(data.get("shared", {}).get("keys", []))
    bad = sorted(shared - {*SCENE_KEYS, *CAMERA_KEYS, *CATEGORY_KEYS})
    if bad:
        raise ValueError(f"{path}: [shared] keys {bad} are no settings")
    maps = bool(render.get("shadow_maps", False))
    ranges = {name: _look_range(path, name, data[name], maps) for name in DRAWN_RANGES}
    _check_disjoint(path, ranges["train"], ranges["heldout"], shared)
    return ranges


def check_looks(looks: str) -> None:
    if looks not in LOOKS:
        raise ValueError(f"looks must be one of {LOOKS}, got {looks!r}")


def draw_look(
    looks: str,
    terrain_seed: int,
    path: Path | str | None = None,
) -> tuple[WorldLook | None, ImagingConfig | None]:
    """The scene's look and the camera's imaging of a world (both None for ``"plain"``).

    Drawn from ``looks``'s range with a stream of its own for every (terrain seed, range), so
    the same world under the training and the held-out range shares nothing but its layout.
    The imaging's camera geometry is `ImagingConfig`'s default; the env sets its camera's.
    """
    check_looks(looks)
    if looks == "plain":
        return None, None
    r = load_look_ranges(path)[looks]
    return sample_look(r, np.random.default_rng([int(terrain_seed), 0x100C5, LOOKS.index(looks)]))


def sample_look(r: LookRange, rng: np.random.Generator) -> tuple[WorldLook, ImagingConfig]:
    """A scene look and a camera imaging drawn from the range ``r`` with ``rng`` (`draw_look`
    gives each world its stream; other scenes, such as `semloco.segmentation.offroad_sim`'s,
    pass their own)."""
    v = {k: r.value(k, rng) for k in SCENE_KEYS if k != "hue_shift_deg"}
    hues = tuple(r.value("hue_shift_deg", rng) for _ in range(HUE_DRAWS))
    moods = tuple(str(m) for m in rng.permutation(r.moods))
    look = WorldLook(moods=moods, hue_shifts_deg=hues, shadow_maps=r.shadow_maps, **v)
    cam = {k: r.value(k, rng) for k in CAMERA_KEYS}
    cam["jpeg_quality"] = round(cam["jpeg_quality"])  # a whole quality
    return look, ImagingConfig(**cam)


def looks_key(looks: str, path: Path | str | None = None) -> str:
    """What a stored result made under ``looks`` is keyed by: ``"plain"``, or the range's name
    and a digest of the appearance file (a changed range walks again)."""
    check_looks(looks)
    if looks == "plain":
        return "plain"
    p = Path(path) if path is not None else default_appearance_path()
    load_look_ranges(p)  # a malformed file is refused here, not keyed
    text = json.dumps(tomllib.loads(p.read_text()), sort_keys=True)  # comments change nothing
    return f"{looks}:{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def looks_of_key(key: str) -> str:
    """The range a `looks_key` names (``"heldout:1a2b…"`` → ``"heldout"``)."""
    name = key.split(":", 1)[0]
    check_looks(name)
    return name
