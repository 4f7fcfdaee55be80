"""Feet on a field's continuous ground (``FieldWorldConfig(foot_contact="surface")``): the compiled
field height and slope are `FieldHeights`' own, and each foot touches only its own plate."""

import dataclasses

import mujoco
import numpy as np
import pytest

from semloco.envs import make_field_env
from semloco.robot import a1
from semloco.terrain import load_catalogue
from semloco.terrain.drag import FOOT_RADIUS_M
from semloco.terrain.field import field_from_mapping
from semloco.terrain.field_heights import FieldHeights
from semloco.terrain.foot_ground import FootGround
from semloco.terrain.heights import BLEND_M
from semloco.terrain.layouts import FieldWorldConfig
from semloco.terrain.surface_kernel import field_height_at
from semloco.terrain.world import TiledWorld

SEED = 1_000_000_003

# 1 m cells: a checkerboard of rock and gravel (corners where the class changes diagonally),
# capped stones beside them, dirt elsewhere
PATCHWORK = field_from_mapping(
    "patchwork",
    {
        "size_m": [6.0, 4.0],
        "cell_m": 1.0,
        "default": "dirt",
        "start": [0.5, 0.5],
        "goal": [5.5, 3.5],
        "grid": ["rgrg..", "grgrcc", "..ccrg", "gg.cgr"],
        "legend": {"r": "rock", "g": "gravel", "c": "capped_rock"},
    },
)

# the walk: from asphalt onto gravel (cobbles, a grip per tile) across a class change at x = 4 m
WALK = field_from_mapping(
    "walk",
    {
        "size_m": [8.0, 6.0],
        "cell_m": 2.0,
        "default": "asphalt",
        "start": [3.0, 3.0],
        "goal": [7.0, 3.0],
        "grid": ["r.gr", "..gg", "rr.g"],
        "legend": {"r": "rock", "g": "gravel"},
    },
)


@pytest.fixture(scope="module")
def catalogue():
    classes = load_catalogue()
    capped = dataclasses.replace(classes["rock"], name="capped_rock", stone_height_m=0.01)
    return {**classes, "capped_rock": capped}


def _boundary_points(heights: FieldHeights, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Points on and within the fade of the cell edges and corners where the class changes,
    and exactly on the cell grid's lines and corners."""
    cell = heights.field.cell_m
    ny, nx = heights.field.shape
    i, j = rng.integers(0, nx + 1, n) * cell, rng.integers(0, ny + 1, n) * cell  # grid corners
    near_x = i + rng.uniform(-1.5, 1.5, n) * BLEND_M
    near_y = j + rng.uniform(-1.5, 1.5, n) * BLEND_M
    along = rng.uniform(0.0, nx * cell, n)
    x = np.concatenate([i, near_x, i, along, near_x])
    y = np.concatenate([j, near_y, rng.uniform(0.0, ny * cell, n), j, j])
    return x, y


def test_the_compiled_field_ground_is_the_height_function_and_its_slope(catalogue):
    heights = FieldHeights(PATCHWORK, catalogue, SEED)
    tables = tuple(heights.tables())
    rng = np.random.default_rng(0)
    bx, by = _boundary_points(heights, rng, 400)
    x = np.concatenate([bx, rng.uniform(-1.0, 7.0, 1000)])  # and anywhere, beyond the field too
    y = np.concatenate([by, rng.uniform(-1.0, 5.0, 1000)])
    got = np.array([field_height_at(tables, a, b) for a, b in zip(x, y, strict=True)])
    want = heights(x, y)
    assert np.ptp(want) > 0.02 and np.mean(want == 0.0) > 0.05  # bumps, and faded to 0 at changes
    np.testing.assert_allclose(got[:, 0], want, rtol=0.0, atol=1e-12)
    e = 1e-6
    slope_x = (heights(x + e, y) - heights(x - e, y)) / (2 * e)
    slope_y = (heights(x, y + e) - heights(x, y - e)) / (2 * e)
    # the slope is the derivative off the cell lines: on a line where the class changes the
    # ground has a kink (it fades to 0 from both sides), which a central difference straddles
    cell = PATCHWORK.cell_m
    smooth = (np.abs(x / cell - np.round(x / cell)) > 1e-4) & (np.abs(y / cell - np.round(y / cell)) > 1e-4)
    assert smooth.sum() > 1300  # those near the lines and those anywhere
    np.testing.assert_allclose(got[smooth, 1], slope_x[smooth], rtol=0.0, atol=1e-4)
    np.testing.assert_allclose(got[smooth, 2], slope_y[smooth], rtol=0.0, atol=1e-4)
    assert np.abs(got[smooth, 1:]).max() > 0.1  # a slope worth the name was compared


def test_a_field_stands_its_feet_on_the_height_field_unless_told(catalogue):
    assert FieldWorldConfig().foot_contact == "hfield"
    with pytest.raises(ValueError, match="foot_contact"):
        FieldWorldConfig(foot_contact="mesh")
    world = TiledWorld.of_field(WALK, catalogue, SEED, textures=False)
    assert world.foot_ground is None
    assert mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, "FR_ground") == -1
    with pytest.raises(TypeError, match="FieldTables"):
        FootGround(object(), world.model)


def _walk_on_plates(catalogue, steps: int):
    """A walk along +x on plates; returns the env and the names of every geom a foot touched
    in any physics substep."""
    env = make_field_env(
        field=WALK, camera=False, terrain_seed=SEED, field_world=FieldWorldConfig(foot_contact="surface")
    )
    m = env.robot.model
    feet = set(np.flatnonzero(np.isin(m.geom_bodyid, env.world.foot_ground.feet)).tolist())
    touched: set[str] = set()

    def record(model, data):  # the contacts of the substep just taken
        for c in data.contact[: data.ncon]:
            for foot, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if foot in feet and other not in feet:
                    touched.add(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, other) or "")

    env.robot.before_substep.append(record)
    env.reset(seed=0)
    for _ in range(steps):
        env.step(np.array([0.5, 0.0], np.float32))
    return env, touched


def _normal(world: TiledWorld, x: float, y: float) -> np.ndarray:
    """The ground's unit normal at (x, y), from the numpy height function's central differences."""
    e, h = 1e-6, world.ground_height
    want = np.array([-(h(x + e, y) - h(x - e, y)) / (2 * e), -(h(x, y + e) - h(x, y - e)) / (2 * e), 1.0])
    return want / np.linalg.norm(want)


def test_on_a_field_walk_every_foot_stands_on_its_own_plate_on_the_ground(catalogue):
    env, touched = _walk_on_plates(catalogue, 9)  # 3 s
    try:
        truth = env.robot.privileged_state()
        assert truth.base_pos_m[0] > 3.9 and not truth.trunk_ground_contact  # it walked onto the gravel
        assert touched == {f"{leg}_ground" for leg in a1.LEG_NAMES}  # every foot, never a tile
        fg, d, m, world = env.world.foot_ground, env.robot.data, env.robot.model, env.world
        fg.place(m, d)
        for leg in range(a1.NUM_LEGS):
            x, y = d.mocap_pos[fg.mocap[leg], :2]
            assert d.mocap_pos[fg.mocap[leg], 2] == pytest.approx(float(world.ground_height(x, y)), abs=1e-12)
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, d.mocap_quat[fg.mocap[leg]])
            np.testing.assert_allclose(rot.reshape(3, 3)[:, 2], _normal(world, x, y), atol=1e-4)
            # the touching point lies a foot radius from the centre, against the normal under it
            centre = d.xpos[fg.feet[leg], :2]
            below = _normal(world, *centre)
            np.testing.assert_allclose(centre - [x, y], FOOT_RADIUS_M * below[:2], atol=1e-6)
            # the grip of the field tile under it (tiles in rows and columns)
            assert m.geom_friction[fg.plates[leg], 0] == world.grip_at(x, y)[0]
    finally:
        env.close()
