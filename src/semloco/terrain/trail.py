"""Trails: ordered terrain segments along a straight path (`TrailSpec`), from TOML or a seed."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from semloco.resources import data_path

TRAILS_DIR = "trails"


@dataclass(frozen=True)
class Segment:
    """A stretch of one terrain class.

    Attributes
    ----------
    terrain : catalogue name of the class.
    length_m : length along the trail.
    slope_deg : constant slope of the stretch (positive uphill).
    """

    terrain: str
    length_m: float
    slope_deg: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.length_m) and 0.5 <= self.length_m <= 5000):
            raise ValueError(
                f"segment of {self.terrain!r}: length_m must be within [0.5, 5000], got {self.length_m}"
            )
        if not (math.isfinite(self.slope_deg) and abs(self.slope_deg) <= 20):
            raise ValueError(
                f"segment of {self.terrain!r}: slope_deg must be within ±20°, got {self.slope_deg}"
            )


@dataclass(frozen=True)
class TrailSpec:
    """A trail: segments laid end to end along +x from x = 0.

    Attributes
    ----------
    name : identifier (the file stem for shipped trails).
    segments : the stretches, in order.
    description : free text.
    """

    name: str
    segments: tuple[Segment, ...]
    description: str = ""
    _starts: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not self.segments:
            raise ValueError(f"trail {self.name!r} has no segments")
        starts = np.concatenate([[0.0], np.cumsum([s.length_m for s in self.segments])])
        object.__setattr__(self, "_starts", starts)

    @property
    def length_m(self) -> float:
        return float(self._starts[-1])

    def terrains(self) -> list[str]:
        """Distinct terrain names, in order of first appearance."""
        return list(dict.fromkeys(s.terrain for s in self.segments))

    def segment_index(self, x_m: float | np.ndarray) -> np.ndarray:
        """Index of the segment at distance ``x_m`` along the trail (clamped to the ends)."""
        idx = np.searchsorted(self._starts, x_m, side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def terrain_at(self, x_m: float) -> str:
        return self.segments[int(self.segment_index(x_m))].terrain

    def segment_start(self, index: int) -> float:
        return float(self._starts[index])

    def altitude(self, x_m: float | np.ndarray) -> np.ndarray:
        """Ground altitude of the slope profile (bumps excluded) at ``x_m``."""
        x = np.clip(np.asarray(x_m, float), 0.0, self.length_m)
        starts, base, slopes = self.altitude_profile()
        i = self.segment_index(x)
        return base[i] + slopes[i] * (x - starts[i])

    def altitude_profile(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per segment: its start (m), the slope profile's altitude there (m) and its slope
        (rise per metre); `altitude` is ``base[i] + slope[i] · (x − start[i])`` in segment ``i``."""
        slopes = np.tan(np.radians([s.slope_deg for s in self.segments]))
        base = np.concatenate([[0.0], np.cumsum(slopes * np.diff(self._starts))])
        return self._starts[:-1].copy(), base[:-1], slopes

    def validate(self, catalogue: dict) -> None:
        """Raise `ValueError` naming any segment terrain missing from ``catalogue``."""
        unknown = sorted({s.terrain for s in self.segments} - set(catalogue))
        if unknown:
            raise ValueError(
                f"trail {self.name!r} uses unknown terrain(s) {unknown}; "
                f"known: {', '.join(sorted(catalogue))}"
            )


def trail_from_mapping(name: str, data: dict, source: str = "") -> TrailSpec:
    """Build a trail from a parsed TOML document (``description``, ``[[segment]]`` tables)."""
    where = source or name
    unknown = sorted(set(data) - {"name", "description", "segment"})
    if unknown:
        raise ValueError(f"{where}: unknown trail keys {unknown}")
    segments = []
    for i, seg in enumerate(data.get("segment", [])):
        extra = sorted(set(seg) - {"terrain", "length_m", "slope_deg", "repeat"})
        if extra or "terrain" not in seg or "length_m" not in seg:
            raise ValueError(
                f"{where}: segment #{i + 1} needs terrain and length_m "
                f"(optional slope_deg, repeat); unknown keys {extra}"
            )
        for _ in range(int(seg.get("repeat", 1))):
            segments.append(Segment(seg["terrain"], float(seg["length_m"]), float(seg.get("slope_deg", 0.0))))
    return TrailSpec(
        name=data.get("name", name), segments=tuple(segments), description=data.get("description", "")
    )


def list_trails() -> list[str]:
    """Names of the shipped trails (``envs/trails/**/*.toml``)."""
    root = data_path("envs") / TRAILS_DIR
    return sorted(p.stem for p in root.rglob("*.toml"))


def load_trail(name_or_path: str | Path, catalogue: dict | None = None) -> TrailSpec:
    """A shipped trail by name, a terrain class name (its course), or a TOML file path.

    Raises
    ------
    ValueError
        For an unknown name (listing the known ones), a malformed file, or a segment
        terrain missing from ``catalogue`` (when given).
    """
    path = Path(name_or_path)
    if path.suffix != ".toml" or not path.is_file():
        root = data_path("envs") / TRAILS_DIR
        found = sorted(root.rglob(f"{name_or_path}.toml")) or sorted(
            root.rglob(f"course_{name_or_path}.toml")
        )
        if not found:
            raise ValueError(
                f"unknown trail {str(name_or_path)!r}; known trails: {', '.join(list_trails())} "
                "(or a terrain name for its course, or a .toml path)"
            )
        path = found[0]
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"cannot read trail {path}: {err}") from err
    trail = trail_from_mapping(path.stem, data, str(path))
    if catalogue is not None:
        trail.validate(catalogue)
    return trail


def generate_trail(
    seed: int,
    terrains: list[str],
    length_m: float,
    segment_m: tuple[float, float] = (8.0, 25.0),
    max_slope_deg: float = 0.0,
    name: str | None = None,
) -> TrailSpec:
    """A random trail: segments of the given terrains (no class twice in a row), seeded."""
    if not terrains:
        raise ValueError("generate_trail needs at least one terrain")
    rng = np.random.default_rng(seed)
    segments, total, last = [], 0.0, None
    while total < length_m:
        choices = [t for t in terrains if t != last] or terrains
        terrain = choices[int(rng.integers(len(choices)))]
        length = float(min(rng.uniform(*segment_m), max(length_m - total, 0.5)))
        length = max(0.5, round(length * 2) / 2)
        slope = float(rng.uniform(-max_slope_deg, max_slope_deg)) if max_slope_deg else 0.0
        segments.append(Segment(terrain, length, round(slope, 1)))
        total += length
        last = terrain
    return TrailSpec(
        name=name or f"generated_{seed}",
        segments=tuple(segments),
        description=f"generated from seed {seed} over {terrains}",
    )
