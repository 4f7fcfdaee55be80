"""The terrain catalogue: looks, labels and physics of each class, from one TOML entry."""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from semloco.resources import data_path
from semloco.terrain.rugd import RUGD_CLASSES
from semloco.terrain.texture import PATTERNS, TextureSpec


@dataclass(frozen=True)
class TerrainClass:
    """One terrain class (see the header of ``envs/terrains.toml`` for every key).

    Physics map onto MuJoCo as: ``friction`` → the friction of every foot contact with the
    class's ground; ``roughness_m`` / ``roughness_wavelength_m`` / ``stones`` → the height
    field; ``layer_height_m`` / ``layer_drag_nspm2`` → the drag on feet moving through
    vegetation or mud (`semloco.terrain.drag.LayerDrag`), which is how soft ground is felt.
    Contact softness is the same stiff one on every class (`semloco.terrain.world.HFIELD_SOLIMP`
    says why). Seven keys are optional (0 = off), so catalogues written before them still load:
    ``friction_spread`` → each height-field tile's friction is ``friction · (1 − spread · u)``
    with ``u`` uniform in [0, 1) per tile and terrain seed (wet or dusty patches);
    ``layer_catch_npm2`` → the pull of the stems a foot gathers while it sweeps through the
    layer below its top, ``k · d²`` for ``d`` swept (`semloco.terrain.drag.LayerDrag`: a
    foot swung over the top sheds them); ``layer_height_spread`` → each patch's layer is
    ``layer_height_m · (1 − spread · u)`` high, ``u`` uniform in [0, 1) per patch and terrain
    seed (`semloco.terrain.heights.patch_layer_height`: the full stand in one place, flattened
    or sparse a stride on); ``stone_height_m`` → the tallest a bump rises above the mean
    ground: higher bumps saturate smoothly there (`semloco.terrain.heights.TerrainHeights`),
    so a class can have many mid-sized stones without rare outliers taller than any swing;
    ``cobble_height_m`` / ``cobble_radius_m`` / ``cobble_spacing_m`` → sparse single stones on
    top of the bumps, one per ``spacing`` cell (`semloco.terrain.cobbles`).
    """

    name: str
    rugd_id: int
    rugd_color: tuple[int, int, int]
    friction: float
    roughness_m: float
    roughness_wavelength_m: float
    stones: float
    layer_height_m: float
    layer_drag_nspm2: float
    texture: TextureSpec
    max_safe_speed_mps: float
    friction_spread: float = 0.0
    layer_catch_npm2: float = 0.0
    stone_height_m: float = 0.0
    cobble_height_m: float = 0.0
    cobble_radius_m: float = 0.0
    cobble_spacing_m: float = 0.0
    layer_height_spread: float = 0.0

    def __post_init__(self):
        def bad(msg):
            return ValueError(f"terrain {self.name!r}: {msg}")

        if not 0 <= self.rugd_id < len(RUGD_CLASSES):
            raise bad(f"rugd_id {self.rugd_id} is not a RUGD id (0 to {len(RUGD_CLASSES) - 1})")
        if tuple(self.rugd_color) != RUGD_CLASSES[self.rugd_id][1]:
            raise bad(
                f"rugd_color {list(self.rugd_color)} is not RUGD's colour for id {self.rugd_id} "
                f"({RUGD_CLASSES[self.rugd_id][0]}: {list(RUGD_CLASSES[self.rugd_id][1])})"
            )
        ranges = {
            "friction": (0.05, 2.0),
            "roughness_m": (0.0, 0.2),
            "roughness_wavelength_m": (0.05, 5.0),
            "stones": (0.0, 1.0),
            "layer_height_m": (0.0, 0.4),
            "layer_drag_nspm2": (0.0, 5000.0),
            "max_safe_speed_mps": (0.0, 3.0),
            "friction_spread": (0.0, 0.9),
            "layer_catch_npm2": (0.0, 100000.0),
            "stone_height_m": (0.0, 0.3),
            "cobble_height_m": (0.0, 0.2),
            "cobble_radius_m": (0.0, 1.0),
            "cobble_spacing_m": (0.0, 5.0),
            "layer_height_spread": (0.0, 0.9),
        }
        for key, (lo, hi) in ranges.items():
            value = getattr(self, key)
            if not (isinstance(value, int | float) and math.isfinite(value) and lo <= value <= hi):
                raise bad(f"{key} = {value!r} outside [{lo}, {hi}]")
        if self.cobble_height_m > 0 and not 0 < self.cobble_radius_m <= self.cobble_spacing_m:
            raise bad(
                f"cobbles need 0 < cobble_radius_m ≤ cobble_spacing_m, got radius {self.cobble_radius_m} "
                f"and spacing {self.cobble_spacing_m}"
            )


OPTIONAL_KEYS = (
    "friction_spread",
    "layer_catch_npm2",
    "stone_height_m",
    "cobble_height_m",
    "cobble_radius_m",
    "cobble_spacing_m",
    "layer_height_spread",
)
"""Catalogue keys that may be left out (they default to 0: no effect)."""

RETIRED_KEYS = ("contact_timeconst_s", "sinkage_m")
"""Catalogue keys of earlier versions. They never reached the simulation (the foot's contact
parameters won every contact), and soft height-field contacts are not usable (see
`semloco.terrain.world.HFIELD_SOLIMP`), so a catalogue that sets them is refused."""


def _terrain_from_table(name: str, table: dict, source: str) -> TerrainClass:
    retired = [k for k in RETIRED_KEYS if k in table]
    if retired:
        raise ValueError(
            f"{source}: terrain {name!r}: {retired} are no longer catalogue keys: every class has the "
            "same stiff contact (soft height-field contacts trap the feet); model soft ground with "
            "layer_height_m and layer_drag_nspm2, and remove these keys"
        )
    known = {f.name for f in fields(TerrainClass)} - {"name"}
    unknown = sorted(set(table) - known)
    missing = sorted(known - set(table) - set(OPTIONAL_KEYS))
    if unknown or missing:
        raise ValueError(f"{source}: terrain {name!r}: unknown keys {unknown}, missing keys {missing}")
    tex = dict(table["texture"])
    tex_unknown = sorted(set(tex) - {"pattern", "colors", "scale"})
    if tex_unknown or tex.get("pattern") not in PATTERNS:
        raise ValueError(
            f"{source}: terrain {name!r}: texture needs pattern in {sorted(PATTERNS)}, "
            f"colors and scale; got {table['texture']!r}"
        )
    texture = TextureSpec(
        pattern=tex["pattern"],
        colors=tuple(tuple(c) for c in tex["colors"]),
        scale=float(tex.get("scale", 1.0)),
    )
    values = {k: v for k, v in table.items() if k != "texture"}
    values["rugd_color"] = tuple(values["rugd_color"])
    return TerrainClass(name=name, texture=texture, **values)


def load_catalogue(path: Path | str | None = None) -> dict[str, TerrainClass]:
    """Read the terrain catalogue (default: the shipped ``envs/terrains.toml``).

    Raises
    ------
    ValueError
        For an unreadable file or an entry with unknown, missing or out-of-range keys,
        naming the terrain and the key.
    """
    path = Path(path) if path is not None else data_path("envs") / "terrains.toml"
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"cannot read terrain catalogue {path}: {err}") from err
    tables = data.get("terrain")
    if not isinstance(tables, dict) or not tables:
        raise ValueError(f"{path}: no [terrain.NAME] tables")
    return {name: _terrain_from_table(name, table, str(path)) for name, table in tables.items()}


def catalogue_digest(classes: list[TerrainClass], exclude: tuple[str, ...] = ()) -> str:
    """A short hash of the classes' entries (less the ``exclude`` keys).

    Benchmarks put it into each stored run's key, so a run measured with other terrain
    physics is walked again instead of reused.
    """
    # an optional key left at its default (0: off) is left out, so a class that does not use it
    # keeps the digest it had before the key existed, and its stored runs stay valid
    entries = [
        {k: v for k, v in asdict(c).items() if k not in exclude and not (k in OPTIONAL_KEYS and v == 0.0)}
        for c in classes
    ]
    text = json.dumps(entries, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def get_terrain(name: str, catalogue: dict[str, TerrainClass] | None = None) -> TerrainClass:
    """The class called ``name``, with an error listing the known names otherwise."""
    catalogue = catalogue if catalogue is not None else load_catalogue()
    if name not in catalogue:
        raise ValueError(f"unknown terrain {name!r}; known terrains: {', '.join(sorted(catalogue))}")
    return catalogue[name]
