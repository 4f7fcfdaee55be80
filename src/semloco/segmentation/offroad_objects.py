"""The objects of the simulated off-road scenes (`semloco.segmentation.offroad_sim`): what RUGD
labels beside a track — trees, bushes, rocks, logs, poles, signs, fences, buildings, vehicles —
each a few primitive geoms, and `Geoms`, which adds geoms to a scene keeping each one's RUGD id.
"""

from __future__ import annotations

import math

import numpy as np

from semloco.terrain.rugd import RUGD_CLASSES

RUGD = {name: i for i, (name, _) in enumerate(RUGD_CLASSES)}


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


class Geoms:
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


def _tree(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    h, r = rng.uniform(3, 9), rng.uniform(0.1, 0.3)
    g.add("tree", type=g.cylinder, size=[r, h / 2, 0], pos=[x, y, h / 2], material="o_bark")
    c = rng.uniform(1.0, 2.5)
    g.add("tree", type=g.ellipsoid, size=[c, c, c * rng.uniform(1, 1.8)], pos=[x, y, h], material="o_leaves")


def _bush(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    r = rng.uniform(0.4, 1.2)
    g.add(
        "bush",
        type=g.ellipsoid,
        size=[r, r * rng.uniform(0.7, 1.3), r * 0.7],
        pos=[x, y, r * 0.4],
        material="o_bush",
    )


def _rock(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    r = rng.uniform(0.2, 1.0)
    g.add(
        "rock",
        type=g.ellipsoid,
        size=[r, r * rng.uniform(0.6, 1.2), r * 0.6],
        pos=[x, y, 0.1],
        material="o_rock",
    )


def _log(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    r, ln = rng.uniform(0.1, 0.3), rng.uniform(1.5, 4)
    g.add(
        "log",
        type=g.cylinder,
        size=[r, ln / 2, 0],
        pos=[x, y, r],
        quat=_quat(yaw, math.pi / 2),
        material="o_wood",
    )


def _pole(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    h = rng.uniform(3, 7)
    g.add("pole", type=g.cylinder, size=[0.08, h / 2, 0], pos=[x, y, h / 2], material="o_metal")


def _sign(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    g.add("pole", type=g.cylinder, size=[0.04, 0.8, 0], pos=[x, y, 0.8], material="o_metal")
    g.add(
        "sign",
        type=g.box,
        size=[0.02, 0.4, 0.3],
        pos=[x, y, 1.8],
        quat=_quat(yaw, 0),
        rgba=[*rng.uniform(0.3, 1.0, 3), 1],
    )


def _fence(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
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


def _building(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    sx, sy, sz = rng.uniform(3, 8), rng.uniform(3, 8), rng.uniform(2.5, 7)
    g.add(
        "building",
        type=g.box,
        size=[sx / 2, sy / 2, sz / 2],
        pos=[x, y * 1.5, sz / 2],
        quat=_quat(yaw, 0),
        material="o_wall",
    )


def _vehicle(g: Geoms, rng: np.random.Generator, x: float, y: float, yaw: float) -> None:
    g.add(
        "vehicle",
        type=g.box,
        size=[2.0, 0.9, 0.7],
        pos=[x, y, 0.75],
        quat=_quat(yaw, 0),
        material="o_car",
    )


OBJECT_BUILDERS = {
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
