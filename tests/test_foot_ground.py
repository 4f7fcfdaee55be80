"""Feet on the continuous ground (``WorldConfig(foot_contact="surface")``): each foot touches its
own plate, laid on the tangent plane of the height function under it, and never a tile."""

import mujoco
import numpy as np
import pytest

from semloco.envs import make_terrain_env
from semloco.robot import a1
from semloco.terrain import Segment, TrailSpec, load_catalogue
from semloco.terrain.drag import FOOT_RADIUS_M
from semloco.terrain.foot_ground import PLATE_GROUP
from semloco.terrain.layouts import WorldConfig
from semloco.terrain.world import TiledWorld

SURFACE = WorldConfig(foot_contact="surface")


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


def test_an_unknown_foot_contact_is_refused_by_name():
    with pytest.raises(ValueError, match="foot_contact"):
        WorldConfig(foot_contact="mesh")


def test_a_world_without_plates_has_no_foot_ground(catalogue):
    world = TiledWorld.of_trail(
        TrailSpec("a", (Segment("asphalt", 4.0),)), catalogue, config=WorldConfig(foot_contact="hfield"),
        textures=False,
    )  # fmt: skip
    assert world.foot_ground is None
    assert mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, "FR_ground") == -1


def _walk(foot_contact: str, terrain: str, steps: int):
    trail = TrailSpec("t", (Segment("asphalt", 2.0), Segment(terrain, 8.0)))
    env = make_terrain_env(
        trail=trail,
        camera=False,
        terrain_seed=1_000_000_003,
        action_mode="speed",
        world_config=WorldConfig(foot_contact=foot_contact),
    )
    env.reset(seed=0)
    touched, heights = set(), []
    for _ in range(steps):
        env.step(np.array([0.5, 0.0], np.float32))
        truth = env.robot.privileged_state()
        touched |= {g for g in truth.foot_ground_geoms if g}
        heights.append(float(truth.base_pos_m[2]))
    return env, touched, np.array(heights)


def test_on_flat_ground_the_plates_carry_the_robot_as_the_height_field_does():
    env_s, touched_s, z_s = _walk("surface", "asphalt", 12)
    env_h, touched_h, z_h = _walk("hfield", "asphalt", 12)
    try:
        assert touched_s and touched_s <= {f"{leg}_ground" for leg in a1.LEG_NAMES}
        assert all(name.startswith("tile") for name in touched_h)
        # the same flat ground, met through another geom: the trunk rides at the same height
        np.testing.assert_allclose(z_s, z_h, atol=3e-3)
        assert env_s.robot.privileged_state().base_pos_m[0] > 2.0  # it walked
    finally:
        env_s.close()
        env_h.close()


def _ground_normal(heights, x: float, y: float, e: float = 1e-4) -> np.ndarray:
    """The ground's unit normal at (x, y), by a finer central difference than the plate's own."""
    slope_x = float(heights(x + e, y) - heights(x - e, y)) / (2 * e)
    slope_y = float(heights(x, y + e) - heights(x, y - e)) / (2 * e)
    n = np.array([-slope_x, -slope_y, 1.0])
    return n / np.linalg.norm(n)


def test_each_plate_is_the_tangent_plane_where_its_foot_would_touch_the_ground(catalogue):
    env, touched, _ = _walk("surface", "rock", 6)
    try:
        fg, d, m, heights = env.world.foot_ground, env.robot.data, env.robot.model, env.world.ground_height
        fg.place(m, d)
        feet = d.xpos[fg.feet]
        for leg in range(a1.NUM_LEGS):
            x, y = d.mocap_pos[fg.mocap[leg], :2]
            assert d.mocap_pos[fg.mocap[leg], 2] == pytest.approx(float(heights(x, y)))  # on the ground
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, d.mocap_quat[fg.mocap[leg]])
            normal = rot.reshape(3, 3)[:, 2]
            np.testing.assert_allclose(normal, _ground_normal(heights, x, y), atol=0.02)
            # the touching point lies a foot radius from the centre, against the normal under the
            # centre (one fixed-point step: exact on a plane, within a curvature's worth elsewhere)
            under = _ground_normal(heights, *feet[leg, :2])
            np.testing.assert_allclose(feet[leg, :2] - [x, y], FOOT_RADIUS_M * under[:2], atol=5e-4)
            assert m.geom_friction[fg.plates[leg], 0] == pytest.approx(env.world.grip_at(x, y)[0])
        assert not any(name.startswith("tile") for name in touched)  # feet never meet a prism
    finally:
        env.close()


def test_the_rest_of_the_robot_still_collides_with_the_height_field(catalogue):
    world = TiledWorld.of_trail(
        TrailSpec("a", (Segment("asphalt", 4.0),)), catalogue, config=SURFACE, textures=False
    )
    m = world.model
    d = mujoco.MjData(m)
    # the trunk lying on the ground: its contacts are with a tile
    d.qpos[:3] = [2.0, 0.0, float(world.ground_height(2.0, 0.0)) + 0.02]
    d.qpos[3:7] = [1, 0, 0, 0]
    d.qpos[7:] = a1.STAND_POSE_RAD
    mujoco.mj_forward(m, d)
    trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, a1.TRUNK_BODY)
    names = {
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        for c in d.contact[: d.ncon]
        if trunk in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2])
        for g in (c.geom1, c.geom2)
    }
    assert any(n and n.startswith("tile") for n in names)
    plates = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_ground") for leg in a1.LEG_NAMES]
    assert set(m.geom_group[plates]) == {PLATE_GROUP}  # no camera draws them


@pytest.mark.parametrize("trail", ["falls_gravel", "falls_rock", "paper_test_trail"])
def test_the_compiled_ground_is_the_height_function_and_its_slope(catalogue, trail):
    from semloco.terrain import load_trail
    from semloco.terrain.heights import TerrainHeights
    from semloco.terrain.surface_kernel import height_at

    spec = load_trail(trail)
    heights = TerrainHeights(spec, catalogue, 1_000_000_003)
    tables = tuple(heights.tables())
    rng = np.random.default_rng(0)
    x = rng.uniform(-1.0, spec.length_m + 1.0, 500)
    y = rng.uniform(-2.5, 2.5, 500)
    got = np.array([height_at(tables, a, b) for a, b in zip(x, y, strict=True)])
    np.testing.assert_allclose(got[:, 0], heights(x, y), atol=1e-12)
    e = 1e-6
    np.testing.assert_allclose(got[:, 1], (heights(x + e, y) - heights(x - e, y)) / (2 * e), atol=1e-4)
    np.testing.assert_allclose(got[:, 2], (heights(x, y + e) - heights(x, y - e)) / (2 * e), atol=1e-4)
