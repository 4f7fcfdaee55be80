"""`FieldHeights`: the ground of a field as a seeded continuous function of world (x, y).

The same bumps as a trail's (`semloco.terrain.heights`: seeded sinusoids at the class's
wavelength, sharp-topped for stony classes, capped stones, cobbles), drawn once per class of
the field, and faded out over `BLEND_M` on both sides of every cell edge or corner where the
class changes, so neighbouring cells always meet. A field is level: its altitude is 0.
`FieldHeights.tables` hands the same function to its compiled twin
(`semloco.terrain.surface_kernel.field_height_at`), which the feet's plates read.
"""

from __future__ import annotations

import numpy as np

from semloco.terrain.catalogue import TerrainClass
from semloco.terrain.field import FieldSpec
from semloco.terrain.heights import BLEND_M, Bumps
from semloco.terrain.surface_kernel import FieldTables

# neighbour offsets (di, dj) in the order of `_differing_neighbours`' last axis: the four
# edges (−x, +x, −y, +y), then the four corners
_NEIGHBOURS = ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1))


def _differing_neighbours(index: np.ndarray) -> np.ndarray:
    """``(ny, nx, 8)``: whether each neighbour of a cell holds another class (the outside of
    the field counts as the same class: the ground does not fade at the field's edge)."""
    ny, nx = index.shape
    padded = np.pad(index, 1, mode="edge")
    out = np.empty((ny, nx, len(_NEIGHBOURS)), bool)
    for k, (di, dj) in enumerate(_NEIGHBOURS):
        out[:, :, k] = padded[1 + dj : 1 + dj + ny, 1 + di : 1 + di + nx] != index
    return out


class FieldHeights:
    """A field's ground height, a continuous seeded function of world (x, y).

    Parameters
    ----------
    field : the field.
    catalogue : terrain classes by name (must cover the field).
    seed : the terrain seed; the same seed gives the same ground.
    """

    def __init__(self, field: FieldSpec, catalogue: dict[str, TerrainClass], seed: int):
        self.field = field
        self.seed = int(seed)
        self.bumps = Bumps([catalogue[name] for name in field.terrains()], seed)
        self._index = field.class_index
        self._differs = _differing_neighbours(self._index)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height at points (x, y) (any matching shapes)."""
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        j, i = self.field.cell_of(x, y)
        return self.bumps(self._index[j, i], x, y) * self._blend(x, y, j, i)

    def _blend(self, x, y, j, i) -> np.ndarray:
        """1 inside a class, falling to 0 at a cell edge or corner where the class changes."""
        cell = self.field.cell_m
        u, v = x - i * cell, y - j * cell  # position inside the cell
        edges = (u, cell - u, v, cell - v)
        corners = (np.hypot(u, v), np.hypot(cell - u, v), np.hypot(u, cell - v), np.hypot(cell - u, cell - v))
        differs = self._differs[j, i]
        to_change = np.full(x.shape, np.inf)
        for k, d in enumerate(edges + corners):
            to_change = np.where(differs[..., k], np.minimum(to_change, d), to_change)
        return np.clip(to_change / BLEND_M, 0.0, 1.0)

    def tables(self) -> FieldTables:
        """This function's numbers for the compiled point evaluator
        (`semloco.terrain.surface_kernel.field_height_at`)."""
        return FieldTables(
            cell_m=float(self.field.cell_m),
            index=np.array(self._index, dtype=np.int64),  # a writable copy of the read-only view
            differs=np.ascontiguousarray(self._differs, dtype=bool),
            blend_m=float(BLEND_M),
            **self.bumps.table_fields(),
        )
