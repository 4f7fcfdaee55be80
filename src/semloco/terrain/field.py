"""Fields: 2-D worlds where terrain classes lie side by side (`FieldSpec`), from TOML or a seed.

A trail lays classes end to end along one line; a field lays them on a plane, so a robot that
may steer can choose its way: a gravel path through deep grass, an asphalt road beside a rocky
field. A field is a coarse grid of square cells, each of one class, spanning
``x ∈ [0, size_x]``, ``y ∈ [0, size_y]`` (metres, the world frame), with a start pose and a
goal. It is declared as data in ``envs/fields/NAME.toml``::

    description = "A road around a patch of deep grass."
    size_m = [40.0, 24.0]        # extent along x and y (multiples of cell_m)
    cell_m = 2.0                 # side of one class cell
    default = "grass"            # class of every cell no region or grid row paints
    start = [3.0, 12.0]          # (x, y) of the start
    start_heading_deg = 0.0      # heading at the start (0: along +x)
    goal = [37.0, 12.0]          # (x, y) of the goal
    goal_radius_m = 1.0          # the goal is reached within this distance

    grid = ["..aaaa..", ...]     # optional: one string per row, the first row at the
    legend = { a = "asphalt" }   #   largest y (as a map reads), one character per cell;
                                 #   "." keeps the default
    [[region]]                   # optional, painted in order over the default and the grid
    terrain = "deep_grass"
    polygon = [[10, 4], [30, 4], [30, 20], [10, 20]]   # vertices (x, y), m

A cell takes the class of the last region whose polygon holds its centre. `generate_field`
draws a field from a seed.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from semloco.resources import data_path

FIELDS_DIR = "fields"
_KEYS = {
    "name", "description", "size_m", "cell_m", "default", "start", "start_heading_deg", "goal",
    "goal_radius_m", "grid", "legend", "region",
}  # fmt: skip


@dataclass(frozen=True)
class FieldSpec:
    """A field: a grid of class cells with a start and a goal.

    Attributes
    ----------
    name : identifier (the file stem for shipped fields).
    cell_m : side of one square cell (m).
    cells : ``(ny, nx)`` class names, row ``j`` covering ``y ∈ [j, j + 1) · cell_m`` and column
        ``i`` covering ``x ∈ [i, i + 1) · cell_m``.
    start_xy_m, goal_xy_m : start and goal positions (m).
    start_heading_rad : heading at the start (0: along +x).
    goal_radius_m : the goal counts as reached within this distance.
    regions : ``(ny, nx)`` index of the declared region (or grid) that painted each cell, −1 for
        the default: a region looks uniform, two regions of one class may differ.
    description : free text.
    """

    name: str
    cell_m: float
    cells: tuple[tuple[str, ...], ...]
    start_xy_m: tuple[float, float]
    goal_xy_m: tuple[float, float]
    start_heading_rad: float = 0.0
    goal_radius_m: float = 1.0
    regions: tuple[tuple[int, ...], ...] | None = None
    description: str = ""
    _index: np.ndarray = field(init=False, repr=False, compare=False)
    _names: tuple[str, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not (math.isfinite(self.cell_m) and 0.5 <= self.cell_m <= 50.0):
            raise ValueError(f"field {self.name!r}: cell_m must be within [0.5, 50] m, got {self.cell_m}")
        widths = {len(row) for row in self.cells}
        if not self.cells or len(widths) != 1 or 0 in widths:
            raise ValueError(f"field {self.name!r}: cells must be a non-empty grid of equal rows")
        names = tuple(dict.fromkeys(c for row in self.cells for c in row))
        lookup = {n: k for k, n in enumerate(names)}
        index = np.array([[lookup[c] for c in row] for row in self.cells], dtype=np.int64)
        object.__setattr__(self, "_names", names)
        object.__setattr__(self, "_index", index)
        if self.regions is None:
            object.__setattr__(self, "regions", tuple(tuple(-1 for _ in row) for row in self.cells))
        elif np.shape(self.regions) != index.shape:
            raise ValueError(f"field {self.name!r}: regions must have the cells' shape {index.shape}")
        for label, (x, y) in (("start", self.start_xy_m), ("goal", self.goal_xy_m)):
            if not self.contains(x, y, margin_m=0.5):
                raise ValueError(
                    f"field {self.name!r}: {label} ({x}, {y}) must lie 0.5 m inside the field "
                    f"x in [0, {self.size_m[0]}], y in [0, {self.size_m[1]}] m"
                )
        if not (math.isfinite(self.goal_radius_m) and self.goal_radius_m > 0):
            raise ValueError(f"field {self.name!r}: goal_radius_m must be > 0, got {self.goal_radius_m}")
        if not math.isfinite(self.start_heading_rad):
            raise ValueError(f"field {self.name!r}: start_heading_rad must be finite")

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``: cells along y and along x."""
        return self._index.shape

    @property
    def size_m(self) -> tuple[float, float]:
        """Extent along x and y (m)."""
        ny, nx = self.shape
        return nx * self.cell_m, ny * self.cell_m

    @property
    def class_index(self) -> np.ndarray:
        """``(ny, nx)`` index into `terrains` of each cell's class (a read-only view)."""
        view = self._index.view()
        view.flags.writeable = False
        return view

    def terrains(self) -> list[str]:
        """Distinct class names, in row-major order of first appearance."""
        return list(self._names)

    def contains(self, x_m, y_m, margin_m: float = 0.0) -> np.ndarray:
        """Whether points lie at least ``margin_m`` inside the field."""
        sx, sy = self.size_m
        x, y = np.asarray(x_m, float), np.asarray(y_m, float)
        return (x >= margin_m) & (x <= sx - margin_m) & (y >= margin_m) & (y <= sy - margin_m)

    def cell_of(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of the cells holding points (x, y), clamped to the field's edge."""
        ny, nx = self.shape
        i = np.clip(np.floor(np.asarray(x_m, float) / self.cell_m).astype(np.int64), 0, nx - 1)
        j = np.clip(np.floor(np.asarray(y_m, float) / self.cell_m).astype(np.int64), 0, ny - 1)
        return j, i

    def terrain_at(self, x_m: float, y_m: float) -> str:
        """The class at one point (the nearest edge cell's for a point outside)."""
        j, i = self.cell_of(x_m, y_m)
        return self.cells[int(j)][int(i)]

    def validate(self, catalogue: dict) -> None:
        """Raise `ValueError` naming any class missing from ``catalogue``."""
        unknown = sorted(set(self._names) - set(catalogue))
        if unknown:
            raise ValueError(
                f"field {self.name!r} uses unknown terrain(s) {unknown}; "
                f"known: {', '.join(sorted(catalogue))}"
            )


def _point_in_polygon(px: np.ndarray, py: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even–odd rule: whether each point (px, py) lies inside the closed ``(k, 2)`` polygon."""
    inside = np.zeros(px.shape, bool)
    xs, ys = polygon[:, 0], polygon[:, 1]
    for k in range(len(polygon)):
        x0, y0, x1, y1 = xs[k - 1], ys[k - 1], xs[k], ys[k]
        crosses = (y0 > py) != (y1 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (px < x_at)
    return inside


def _pair(where: str, key: str, value) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {key} must be two numbers [x, y], got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{where}: {key} must be finite, got {value!r}")
    return x, y


def _paint_grid(where: str, data: dict, cells: list[list[str]], regions: list[list[int]]) -> None:
    rows, legend = data["grid"], data.get("legend", {})
    if not isinstance(rows, list) or len(rows) != len(cells) or any(not isinstance(r, str) for r in rows):
        raise ValueError(f"{where}: grid must be a list of {len(cells)} strings (one per row of cells)")
    for k, row in enumerate(rows):
        if len(row) != len(cells[0]):
            raise ValueError(f"{where}: grid row {k + 1} has {len(row)} cells, the field {len(cells[0])}")
        j = len(cells) - 1 - k  # the first row is the field's top edge (largest y)
        for i, char in enumerate(row):
            if char == ".":
                continue
            if char not in legend:
                raise ValueError(f"{where}: grid character {char!r} (row {k + 1}) is not in the legend")
            cells[j][i], regions[j][i] = str(legend[char]), len(data.get("region", []))


def _paint_regions(where: str, data: dict, cell_m: float, cells: list[list[str]], regions: list[list[int]]):
    ny, nx = len(cells), len(cells[0])
    cx, cy = np.meshgrid((np.arange(nx) + 0.5) * cell_m, (np.arange(ny) + 0.5) * cell_m)
    for r, region in enumerate(data.get("region", [])):
        extra = sorted(set(region) - {"terrain", "polygon"})
        if extra or "terrain" not in region or "polygon" not in region:
            raise ValueError(f"{where}: region #{r + 1} needs terrain and polygon; unknown keys {extra}")
        polygon = np.array([_pair(where, f"region #{r + 1} vertex", v) for v in region["polygon"]])
        if len(polygon) < 3:
            raise ValueError(f"{where}: region #{r + 1} polygon needs at least 3 vertices")
        inside = _point_in_polygon(cx, cy, polygon)
        if not inside.any():
            raise ValueError(f"{where}: region #{r + 1} ({region['terrain']}) holds no cell centre")
        for j, i in zip(*np.nonzero(inside), strict=True):
            cells[j][i], regions[j][i] = str(region["terrain"]), r


def field_from_mapping(name: str, data: dict, source: str = "") -> FieldSpec:
    """Build a field from a parsed TOML document (the keys of the module docstring)."""
    where = source or name
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown field keys {unknown}")
    missing = sorted({"size_m", "cell_m", "default", "start", "goal"} - set(data))
    if missing:
        raise ValueError(f"{where}: missing field keys {missing}")
    cell_m = float(data["cell_m"])
    size = _pair(where, "size_m", data["size_m"])
    counts = [s / cell_m for s in size]
    if any(c < 1 or abs(c - round(c)) > 1e-9 for c in counts):
        raise ValueError(f"{where}: size_m {list(size)} must be whole multiples of cell_m = {cell_m}")
    nx, ny = (round(c) for c in counts)
    cells = [[str(data["default"])] * nx for _ in range(ny)]
    regions = [[-1] * nx for _ in range(ny)]
    if "grid" in data:
        _paint_grid(where, data, cells, regions)
    elif "legend" in data:
        raise ValueError(f"{where}: legend given without a grid")
    _paint_regions(where, data, cell_m, cells, regions)
    return FieldSpec(
        name=data.get("name", name),
        cell_m=cell_m,
        cells=tuple(tuple(row) for row in cells),
        start_xy_m=_pair(where, "start", data["start"]),
        goal_xy_m=_pair(where, "goal", data["goal"]),
        start_heading_rad=math.radians(float(data.get("start_heading_deg", 0.0))),
        goal_radius_m=float(data.get("goal_radius_m", 1.0)),
        regions=tuple(tuple(row) for row in regions),
        description=str(data.get("description", "")),
    )


def list_fields() -> list[str]:
    """Names of the shipped fields (``envs/fields/*.toml``)."""
    return sorted(p.stem for p in (data_path("envs") / FIELDS_DIR).glob("*.toml"))


def load_field(name_or_path: str | Path, catalogue: dict | None = None) -> FieldSpec:
    """A shipped field by name, or a TOML file path.

    Raises
    ------
    ValueError
        For an unknown name (listing the known ones), a malformed file, or a class missing
        from ``catalogue`` (when given).
    """
    path = Path(name_or_path)
    if path.suffix != ".toml" or not path.is_file():
        path = data_path("envs") / FIELDS_DIR / f"{name_or_path}.toml"
        if not path.is_file():
            raise ValueError(
                f"unknown field {str(name_or_path)!r}; known fields: {', '.join(list_fields())} "
                "(or a .toml path)"
            )
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"cannot read field {path}: {err}") from err
    spec = field_from_mapping(path.stem, data, str(path))
    if catalogue is not None:
        spec.validate(catalogue)
    return spec


def generate_field(
    seed: int,
    terrains: list[str],
    size_m: tuple[float, float] = (40.0, 24.0),
    cell_m: float = 2.0,
    patches: int = 4,
    name: str | None = None,
) -> FieldSpec:
    """A random field: ``terrains[0]`` everywhere, then ``patches`` rectangles of the other
    classes at seeded places and sizes; start and goal near the two ends of the long axis."""
    if not terrains:
        raise ValueError("generate_field needs at least one terrain")
    rng = np.random.default_rng(seed)
    nx, ny = round(size_m[0] / cell_m), round(size_m[1] / cell_m)
    if nx < 4 or ny < 2:
        raise ValueError(f"generate_field: size_m {size_m} holds fewer than 4 by 2 cells of {cell_m} m")
    cells = [[terrains[0]] * nx for _ in range(ny)]
    regions = [[-1] * nx for _ in range(ny)]
    others = terrains[1:] or terrains
    for r in range(patches):
        w, h = int(rng.integers(2, max(3, nx // 3))), int(rng.integers(2, max(3, ny // 2)))
        i0, j0 = int(rng.integers(1, max(2, nx - w))), int(rng.integers(0, max(1, ny - h + 1)))
        terrain = others[int(rng.integers(len(others)))]
        for j in range(j0, min(j0 + h, ny)):
            for i in range(i0, min(i0 + w, nx - 1)):
                cells[j][i], regions[j][i] = terrain, r
    mid = ny * cell_m / 2
    return FieldSpec(
        name=name or f"field_{seed}",
        cell_m=cell_m,
        cells=tuple(tuple(row) for row in cells),
        start_xy_m=(cell_m / 2 + 0.5, mid),
        goal_xy_m=(nx * cell_m - cell_m / 2 - 0.5, mid),
        regions=tuple(tuple(row) for row in regions),
        description=f"generated from seed {seed}",
    )
