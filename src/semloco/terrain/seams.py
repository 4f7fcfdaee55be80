"""Patchy transitions between classes: where two classes meet, each spills over onto the other.

A real trail seldom changes surface along a line: grass tufts reach onto the gravel, gravel is
scattered over the first metre of asphalt. The ground's tiles each show one class, so without
help the camera sees a hard, straight seam at every class change. Here a pool of
`PATCH_SLOTS` visual-only patches (thin discs, flat-topped so they shade as the ground does;
contype and conaffinity 0: the physics never sees them) lies along the seams of the tiles
around the robot, each painted with the material of the class *across* the seam, at a
distance into its host tile that thins out away from the seam. Their RUGD label is the
class they show, so a segmentation image labels what the camera sees.

Where a seam runs is its layout's (`semloco.terrain.layouts`, ``seams``); how many patches a
metre of seam carries is the look's (`WorldLook.seam_patches_per_m`). A seam's patches are
drawn from the terrain seed and the seam's tiles alone, so a place always looks the same.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import mujoco
import numpy as np

from semloco.terrain.rugd import RUGD_VOID

PATCH_SLOTS = 160
"""Patches in the pool; seams nearest the robot are filled first."""
PATCH_HALF_THICKNESS_M = 0.004
PATCH_RADIUS_M = (0.03, 0.12)
"""A patch's radius is drawn from this range (m); overlapping discs make ragged blobs."""
SPREAD_M = 0.25
"""Scale of a patch's distance from its seam into the host tile (half-normal, m)."""
REACH_M = 0.6
"""No patch lies further than this from its seam."""
PARKED_Z_M = -60.0


@dataclass(frozen=True)
class Seam:
    """Where two tiles of different classes meet: the edge from ``start`` to ``end`` (x, y in
    m); ``normal`` points from tile ``a`` into tile ``b``."""

    a: object
    b: object
    start: tuple[float, float]
    end: tuple[float, float]
    normal: tuple[float, float]

    @property
    def midpoint(self) -> tuple[float, float]:
        return (self.start[0] + self.end[0]) / 2, (self.start[1] + self.end[1]) / 2


def add_patches(spec: mujoco.MjSpec, material: str, slots: int = PATCH_SLOTS) -> None:
    """``slots`` visual-only patches (``patch{k}``) in the world body, parked, with
    ``material`` until placed."""
    for k in range(slots):
        spec.worldbody.add_geom(
            name=f"patch{k}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.1, PATCH_HALF_THICKNESS_M, 0.0],
            pos=[0.0, 0.0, PARKED_Z_M], contype=0, conaffinity=0, group=2, material=material,
        )  # fmt: skip


class SeamPatches:
    """The patches of one world (see the module docstring).

    Parameters
    ----------
    model : the compiled model holding `add_patches`'s geoms.
    seed : the world's terrain seed.
    per_m : patches per metre of seam (both sides together).
    ground_z : ground height (m) at points (x, y).
    """

    def __init__(self, model: mujoco.MjModel, seed: int, per_m: float, ground_z):
        self.model, self.seed, self.per_m, self._ground_z = model, int(seed), float(per_m), ground_z
        self.geoms = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"patch{k}") for k in range(PATCH_SLOTS)]
        )
        self._placed: dict[tuple, np.ndarray] = {}  # seam's tiles → its patches with their ground z

    def seam_patches(self, seam: Seam) -> np.ndarray:
        """(n, 4): x, y, radius, and which side hosts it (0: ``a``, 1: ``b``) of
        the patches of ``seam`` (the same for every call: drawn from the seed and its tiles)."""
        key = zlib.crc32(repr((seam.a, seam.b)).encode())
        rng = np.random.default_rng([self.seed, key, 0x5EA3])
        (x0, y0), (x1, y1), (nx, ny) = seam.start, seam.end, seam.normal
        n = int(rng.poisson(self.per_m * math.hypot(x1 - x0, y1 - y0)))
        t = rng.random(n)
        side = rng.integers(0, 2, n)  # host: 0 → tile a (behind the normal), 1 → tile b
        depth = np.minimum(np.abs(rng.normal(0.0, SPREAD_M, n)), REACH_M) * np.where(side == 1, 1.0, -1.0)
        x, y = x0 + t * (x1 - x0) + depth * nx, y0 + t * (y1 - y0) + depth * ny
        return np.column_stack([x, y, rng.uniform(*PATCH_RADIUS_M, n), side])

    def place(self, seams: list[Seam], materials: dict, labels: dict, near_xy) -> np.ndarray:
        """Lay the patches of ``seams`` (nearest ``near_xy`` first) and park the rest.

        ``materials`` and ``labels`` give each tile's material id and RUGD id; a patch takes
        those of the tile across the seam from its host. Returns the RUGD id of every patch
        slot (void for the parked ones)."""
        m = self.model
        m.geom_pos[self.geoms, 2] = PARKED_Z_M
        slot_labels = np.full(len(self.geoms), RUGD_VOID, np.int32)
        order = np.argsort([math.dist(s.midpoint, near_xy) for s in seams]) if seams else []
        k = 0
        for i in order:
            seam = seams[i]
            rows = self._on_ground(seam)[: len(self.geoms) - k]
            for x, y, radius, side, z in rows:
                shown = seam.a if side == 1 else seam.b  # the class across the seam
                g = self.geoms[k]
                m.geom_pos[g] = [x, y, z + 0.5 * PATCH_HALF_THICKNESS_M]
                m.geom_size[g] = [radius, PATCH_HALF_THICKNESS_M, 0.0]
                m.geom_matid[g] = materials[shown]
                slot_labels[k] = labels[shown]
                k += 1
            if k == len(self.geoms):
                break
        return slot_labels

    def _on_ground(self, seam: Seam) -> np.ndarray:
        """`seam_patches` with the ground's height under each as a fifth column, computed once
        per seam (the window moves every tile; a seam stays in it for many)."""
        key = (seam.a, seam.b)
        rows = self._placed.get(key)
        if rows is None:
            rows = self.seam_patches(seam)
            rows = self._placed[key] = np.column_stack([rows, self._ground_z(rows[:, 0], rows[:, 1])])
        return rows
