"""Trees beside a trail: shadow casters for the camera, never touched by the robot.

A tree is a trunk (cylinder) and a canopy (ellipsoid), both visual only (contype and
conaffinity 0: no contact, no force, no change to the physics). They stand beyond the
trail's edge, in seeded places per `BLOCK_M` of trail, so a stretch always shows the same
trees; a pool of `TREE_SLOTS` trees follows the robot, the blocks around it placed and the
rest parked below the world, as the ground's tiles are streamed.

A canopy's shadow is drawn as a *shade*: a thin, translucent black ellipse on the ground
where the canopy's shadow falls for the look's sun (offset by its height over the tangent of
the sun's elevation, stretched along the sun's azimuth, cut to the trail), as dark as the
sun's share of the light there. It stands in for a shadow map, which a CPU renderer draws at
several times a frame's cost (docs/results/looks_round4/cost.json); a look with
``shadow_maps`` draws real shadows instead, and no shades.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from semloco.terrain.appearance import WorldLook

BLOCK_M = 10.0
"""Length of trail whose trees are drawn together (a block's trees depend on it alone)."""
BLOCKS_BEHIND, BLOCKS_AHEAD = 1, 2
"""The blocks around the robot's that carry trees: their shadows reach the camera's view."""
TREES_PER_BLOCK_MAX = 5
TREE_SLOTS = TREES_PER_BLOCK_MAX * (BLOCKS_BEHIND + 1 + BLOCKS_AHEAD)
PARKED_Z_M = -60.0
EDGE_GAP_M = (0.3, 2.5)
"""How far beyond the trail's edge a trunk stands (m)."""
TRUNK_COLOUR = np.array([0.30, 0.22, 0.15, 1.0])
CANOPY_COLOURS = np.array([[0.16, 0.30, 0.10, 1.0], [0.22, 0.34, 0.12, 1.0], [0.28, 0.30, 0.12, 1.0]])


SHADE_HALF_THICKNESS_M = 0.012
"""A shade's half thickness: it lies this much above the ground under its centre."""


def add_trees(spec: mujoco.MjSpec, slots: int = TREE_SLOTS) -> None:
    """``slots`` trees (``tree{k}_trunk``, ``tree{k}_canopy``, ``tree{k}_shade``) in the world
    body, parked."""
    for k in range(slots):
        for part, kind, size in (
            ("trunk", mujoco.mjtGeom.mjGEOM_CYLINDER, [0.12, 1.5, 0.0]),
            ("canopy", mujoco.mjtGeom.mjGEOM_ELLIPSOID, [1.2, 1.2, 1.0]),
            ("shade", mujoco.mjtGeom.mjGEOM_ELLIPSOID, [1.0, 1.0, SHADE_HALF_THICKNESS_M]),
        ):
            spec.worldbody.add_geom(
                name=f"tree{k}_{part}", type=kind, size=size, pos=[0.0, 0.0, PARKED_Z_M],
                contype=0, conaffinity=0, group=2, rgba=list(TRUNK_COLOUR),
            )  # fmt: skip


class TreeLine:
    """The trees of one trail world (see the module docstring).

    Parameters
    ----------
    model : the compiled model holding `add_trees`'s geoms.
    seed : the world's terrain seed (where the trees stand).
    look : the world's look (`WorldLook`): the trees' density and the sun their shades follow.
    half_width_m : half the trail's width (the trees stand beyond it).
    ground_z : ground height (m) at points (x, y), for the trunks' feet and the shades.
    """

    def __init__(self, model: mujoco.MjModel, seed: int, look: WorldLook, half_width_m: float, ground_z):
        self.model, self.seed, self.look = model, int(seed), look
        self.per_block = look.trees_per_10m * BLOCK_M / 10.0
        self.half_width_m, self._ground_z = half_width_m, ground_z

        def ids(part: str) -> np.ndarray:
            return np.array(
                [
                    mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"tree{k}_{part}")
                    for k in range(TREE_SLOTS)
                ]
            )

        self.trunks, self.canopies, self.shades = ids("trunk"), ids("canopy"), ids("shade")
        self.geoms = np.concatenate([self.trunks, self.canopies, self.shades])
        direct = look.sun_intensity * math.sin(math.radians(look.sun_elevation_deg))
        self._shade_alpha = 0.0 if look.shadow_maps else direct / (direct + look.ambient + 1e-9)
        self._block: int | None = None

    def block_trees(self, block: int) -> np.ndarray:
        """(n, 7): x, y, trunk radius, trunk height, canopy radius, canopy height, colour index
        of the trees of one block (the same for every call)."""
        rng = np.random.default_rng([self.seed, int(block) + 2**31, 0x7EE5])
        n = min(int(rng.poisson(self.per_block)), TREES_PER_BLOCK_MAX)
        x = (block + rng.random(n)) * BLOCK_M
        side = rng.choice([-1.0, 1.0], n)
        canopy_r = rng.uniform(0.9, 1.8, n)
        y = side * (self.half_width_m + rng.uniform(*EDGE_GAP_M, n) + 0.15)
        return np.column_stack([
            x, y, rng.uniform(0.1, 0.2, n), rng.uniform(1.8, 3.2, n), canopy_r,
            rng.uniform(0.6, 1.0, n) * canopy_r, rng.integers(0, len(CANOPY_COLOURS), n),
        ])  # fmt: skip

    def update(self, x_m: float) -> bool:
        """Place the trees of the blocks around ``x_m``; True when they moved."""
        block = math.floor(x_m / BLOCK_M)
        if block == self._block:
            return False
        self._block = block
        m = self.model
        rows = np.concatenate(
            [self.block_trees(b) for b in range(block - BLOCKS_BEHIND, block + BLOCKS_AHEAD + 1)]
        )
        edge_y = np.clip(rows[:, 1], -self.half_width_m, self.half_width_m)  # the ground ends at the edge
        feet_z = self._ground_z(rows[:, 0], edge_y)
        m.geom_pos[self.geoms, 2] = PARKED_Z_M
        for k, ((x, y, r, h, cr, ch, colour), z) in enumerate(zip(rows, feet_z, strict=True)):
            trunk, canopy = self.trunks[k], self.canopies[k]
            m.geom_pos[trunk] = [x, y, z + h / 2]
            m.geom_size[trunk] = [r, h / 2, 0.0]
            m.geom_rgba[trunk] = TRUNK_COLOUR
            m.geom_pos[canopy] = [x, y, z + h + 0.6 * ch]
            m.geom_size[canopy] = [cr, cr, ch]
            m.geom_rgba[canopy] = CANOPY_COLOURS[int(colour)]
            self._place_shade(self.shades[k], x, y, h + 0.6 * ch, cr)
        return True

    def _place_shade(self, geom: int, x: float, y: float, height_m: float, radius_m: float) -> None:
        """The canopy's shade on the trail (left parked where it falls beside it)."""
        if self._shade_alpha <= 0:
            return
        look = self.look
        el, az = math.radians(look.sun_elevation_deg), math.radians(look.sun_azimuth_deg)
        reach = height_m / math.tan(el)
        cx, cy = x - reach * math.cos(az), y - reach * math.sin(az)
        along = radius_m / math.sin(el)  # stretched along the sun's azimuth
        # the stretched ellipse's extent along x and y, as an axis-aligned ellipse cut to the trail
        ax = math.hypot(along * math.cos(az), radius_m * math.sin(az))
        ay = math.hypot(along * math.sin(az), radius_m * math.cos(az))
        lo, hi = max(cy - ay, -self.half_width_m), min(cy + ay, self.half_width_m)
        if hi - lo < 0.05:
            return
        cy, ay = (lo + hi) / 2, (hi - lo) / 2
        z = float(self._ground_z(np.array([cx]), np.array([cy]))[0])
        m = self.model
        m.geom_pos[geom] = [cx, cy, z + SHADE_HALF_THICKNESS_M]
        m.geom_size[geom] = [ax, ay, SHADE_HALF_THICKNESS_M]
        m.geom_rgba[geom] = [0.0, 0.0, 0.0, self._shade_alpha]
