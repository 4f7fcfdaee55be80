import dataclasses

import mujoco
import numpy as np
import pytest

from semloco.bench.results import SweepTrial
from semloco.bench.sweep import max_safe_speed, set_catalogue_value
from semloco.resources import data_path
from semloco.robot import a1
from semloco.terrain import (
    RUGD_CLASSES,
    Segment,
    TrailSpec,
    generate_trail,
    list_trails,
    load_catalogue,
    load_trail,
    make_texture,
)
from semloco.terrain.layouts import WorldConfig
from semloco.terrain.world import TiledWorld

REQUIRED = {
    "asphalt",
    "concrete",
    "gravel",
    "rock",
    "dirt",
    "mud",
    "mulch",
    "moss",
    "sand",
    "grass",
    "deep_grass",
}


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


def test_catalogue_has_every_required_class_with_its_rugd_colour(catalogue):
    assert set(catalogue) >= REQUIRED
    for c in catalogue.values():
        assert tuple(c.rugd_color) == RUGD_CLASSES[c.rugd_id][1]
    # the classes that resist legs moving through them
    for name in ("grass", "deep_grass", "mud", "sand"):
        assert catalogue[name].layer_height_m > 0 and catalogue[name].layer_drag_nspm2 > 0
    assert catalogue["deep_grass"].layer_height_m > catalogue["grass"].layer_height_m


def test_malformed_catalogue_entries_are_named(tmp_path):
    good = (data_path("envs") / "terrains.toml").read_text()
    bad = tmp_path / "t.toml"
    bad.write_text(good.replace("friction = 0.9", "fricton = 0.9", 1))
    with pytest.raises(ValueError, match=r"asphalt.*fricton"):
        load_catalogue(bad)
    bad.write_text(set_catalogue_value(good, "rock", "friction", -1.0))
    with pytest.raises(ValueError, match=r"rock.*friction"):
        load_catalogue(bad)
    bad.write_text(good.replace("rugd_color = [64, 64, 64]", "rugd_color = [1, 2, 3]"))
    with pytest.raises(ValueError, match="rugd_color"):
        load_catalogue(bad)
    bad.write_text("[terrain.x\n")
    with pytest.raises(ValueError, match="cannot read"):
        load_catalogue(bad)


def test_shipped_trails_load_and_the_paper_trail_is_450m(catalogue):
    names = list_trails()
    for name in names:
        load_trail(name, catalogue)
    assert {f"course_{c}" for c in REQUIRED} <= set(names)
    paper = load_trail("paper_test_trail", catalogue)
    assert paper.length_m == pytest.approx(450.0)
    assert set(paper.terrains()) == {"deep_grass", "grass", "gravel", "asphalt"}
    assert sum(1 for s in paper.segments if s.terrain == "deep_grass") >= 3  # several alternations
    assert load_trail("rock").name == "course_rock"  # a class name gives its course


def test_unknown_trail_or_terrain_is_a_clear_error(tmp_path, catalogue):
    with pytest.raises(ValueError, match=r"unknown trail 'nowhere'.*paper_test_trail"):
        load_trail("nowhere")
    f = tmp_path / "t.toml"
    f.write_text('[[segment]]\nterrain = "lava"\nlength_m = 5.0\n')
    with pytest.raises(ValueError, match="lava"):
        load_trail(f, catalogue)
    f.write_text('[[segment]]\nterrain = "rock"\nlenght_m = 5.0\n')
    with pytest.raises(ValueError, match="length_m"):
        load_trail(f)


def test_generated_trails_are_seeded(catalogue):
    a = generate_trail(3, ["grass", "rock", "asphalt"], 100.0)
    assert a == generate_trail(3, ["grass", "rock", "asphalt"], 100.0)
    assert a != generate_trail(4, ["grass", "rock", "asphalt"], 100.0)
    assert a.length_m >= 100.0
    assert all(x.terrain != y.terrain for x, y in zip(a.segments, a.segments[1:], strict=False))


def test_trail_geometry_altitude_follows_slopes():
    t = TrailSpec("ramp", (Segment("asphalt", 10.0), Segment("asphalt", 10.0, slope_deg=10.0)))
    assert t.altitude(10.0) == pytest.approx(0.0)
    assert t.altitude(20.0) == pytest.approx(10.0 * np.tan(np.radians(10.0)))
    assert t.terrain_at(15.0) == "asphalt" and int(t.segment_index(15.0)) == 1


def test_textures_are_seeded_and_classes_look_different(catalogue):
    a = make_texture(catalogue["grass"].texture, 1, 64)
    assert a.shape == (64, 64, 3) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, make_texture(catalogue["grass"].texture, 1, 64))
    assert not np.array_equal(a, make_texture(catalogue["grass"].texture, 2, 64))
    means = {n: make_texture(c.texture, 0, 64).reshape(-1, 3).mean(0) for n, c in catalogue.items()}
    assert np.linalg.norm(means["asphalt"] - means["sand"]) > 100


def test_streamed_world_keeps_a_window_of_tiles_around_the_robot(catalogue):
    trail = load_trail("paper_test_trail", catalogue)
    world = TiledWorld.of_trail(trail, catalogue, seed=0, config=WorldConfig(tiles=16, tiles_behind=4))
    cfg = world.layout.config
    for x in (1.5, 120.0, 300.25, 449.0):
        world.update(x, 0.0)
        held = np.sort([t for t in world.tile_keys if t is not None]) * cfg.tile_length_m
        assert held.min() <= max(x - 1.5, 0.0) and held.max() + cfg.tile_length_m >= min(
            x + 5.0, trail.length_m
        )
        assert len(set(world.tile_keys)) == len(world.tile_keys)  # no tile twice
    # the height field is continuous across tiles: sample the shared edge from both sides
    m = world.model
    slots = np.argsort([-1 if t is None else t for t in world.tile_keys])
    a, b = slots[-2], slots[-1]
    ha = m.hfield_data[m.hfield_adr[world.tile_hfields[a]] :][: cfg.nrow * cfg.ncol].reshape(
        cfg.nrow, cfg.ncol
    )
    hb = m.hfield_data[m.hfield_adr[world.tile_hfields[b]] :][: cfg.nrow * cfg.ncol].reshape(
        cfg.nrow, cfg.ncol
    )
    za = m.body_pos[world.tile_bodies[a], 2] + ha[:, -1] * cfg.elevation_m
    zb = m.body_pos[world.tile_bodies[b], 2] + hb[:, 0] * cfg.elevation_m
    np.testing.assert_allclose(za, zb, atol=1e-4)


def test_a_tile_gets_its_class_physics_and_label(catalogue):
    trail = TrailSpec("two", (Segment("asphalt", 3.0), Segment("mud", 3.0)))
    world = TiledWorld.of_trail(trail, catalogue, seed=0, config=WorldConfig(tiles=12, tiles_behind=2))
    m = world.model
    for slot, tile in enumerate(world.tile_keys):
        if tile is None:
            continue
        cls = catalogue["asphalt" if tile * world.layout.config.tile_length_m < 3.0 else "mud"]
        g = world.tile_geoms[slot]
        assert m.geom_friction[g, 0] == pytest.approx(cls.friction)
        assert world.geom_labels[g] == cls.rugd_id


def test_a_foot_contact_takes_the_terrain_friction_not_the_foots(catalogue):
    # the A1 foot geoms have contact priority 1; were the tiles below it, every contact would
    # take the foot's 0.8 and moss would grip like asphalt
    trail = TrailSpec("moss", (Segment("moss", 4.0),))
    # the feet on the tiles themselves (plates take the tile's grip: tests/test_foot_ground.py)
    config = WorldConfig(tiles=12, tiles_behind=2, foot_contact="hfield")
    world = TiledWorld.of_trail(trail, catalogue, seed=0, config=config)
    m = world.model
    d = mujoco.MjData(m)
    d.qpos[:3] = [2.0, 0.0, world.ground_height(2.0, 0.0) + 0.30]
    d.qpos[3:7] = [1, 0, 0, 0]
    d.qpos[7:] = a1.STAND_POSE_RAD
    mujoco.mj_forward(m, d)
    feet = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot_collision") for leg in a1.LEG_NAMES}
    lowest = min(d.geom_xpos[g][2] for g in feet)  # a foot centre 1.5 cm above the ground: touching
    d.qpos[2] -= lowest - (float(world.ground_height(2.0, 0.0)) + 0.015)
    mujoco.mj_forward(m, d)
    frictions = [
        d.contact[i].friction[0] for i in range(d.ncon) if {d.contact[i].geom1, d.contact[i].geom2} & feet
    ]
    assert frictions, "no foot touched the ground"
    assert frictions == pytest.approx([catalogue["moss"].friction] * len(frictions))


def test_bumps_finer_than_the_height_field_are_refused(catalogue):
    fine = dataclasses.replace(catalogue["gravel"], roughness_wavelength_m=0.12)
    trail = TrailSpec("fine", (Segment("gravel", 3.0),))
    with pytest.raises(ValueError, match=r"gravel.*roughness_wavelength_m.*finer than the height field"):
        TiledWorld.of_trail(trail, {**catalogue, "gravel": fine}, seed=0)


def test_a_catalogue_with_retired_softness_keys_is_refused(tmp_path):
    good = (data_path("envs") / "terrains.toml").read_text()
    bad = tmp_path / "old.toml"
    bad.write_text(good.replace("friction = 0.9", "friction = 0.9\nsinkage_m = 0.001", 1))
    with pytest.raises(ValueError, match=r"asphalt.*sinkage_m.*no longer"):
        load_catalogue(bad)


def test_max_safe_speed_needs_every_slower_speed_to_pass():
    rows = [
        SweepTrial(
            terrain="gravel",
            speed_mps=s,
            trial=0,
            success=ok,
            failure=None if ok else "fall",
            x_m=0.0,
            time_s=0.0,
        )
        for s, ok in [(0.5, True), (0.75, True), (1.0, False), (1.25, True)]
    ]
    assert max_safe_speed(rows, [0.5, 0.75, 1.0, 1.25]) == 0.75


def test_catalogue_digest_follows_the_physics_but_not_the_measured_safe_speed(catalogue):
    from semloco.terrain.catalogue import catalogue_digest

    gravel = catalogue["gravel"]
    base = catalogue_digest([gravel], exclude=("max_safe_speed_mps",))
    slippery = dataclasses.replace(gravel, friction=0.3)
    remeasured = dataclasses.replace(gravel, max_safe_speed_mps=0.5)
    assert catalogue_digest([slippery], exclude=("max_safe_speed_mps",)) != base
    assert catalogue_digest([remeasured], exclude=("max_safe_speed_mps",)) == base


def test_a_stored_trail_run_is_keyed_by_the_checkpoint_contents(tmp_path):
    from semloco.bench.trail import trail_runs

    ckpt = tmp_path / "policy.pt"
    ckpt.write_bytes(b"first")
    (first,) = trail_runs([f"learned:{ckpt}"], "course_gravel")
    ckpt.write_bytes(b"retrained")  # same file name, another policy
    (second,) = trail_runs([f"learned:{ckpt}"], "course_gravel")
    assert second.physics == first.physics and second.checkpoint != first.checkpoint
    (fixed,) = trail_runs(["fixed-slow"], "course_gravel")
    assert (fixed.physics, fixed.checkpoint) == (first.physics, "")


def test_textures_painted_later_are_the_ones_a_world_builds_with(catalogue):
    trail = load_trail("mixed_short", catalogue)
    eager = TiledWorld.of_trail(trail, catalogue, seed=2)
    lazy = TiledWorld.of_trail(trail, catalogue, seed=2, textures=False)
    assert eager.textures_painted and not lazy.textures_painted
    assert not np.array_equal(eager.model.tex_data, lazy.model.tex_data)
    lazy.paint_textures()
    np.testing.assert_array_equal(eager.model.tex_data, lazy.model.tex_data)


def _array_drag(world, pos, prev, dt):
    """The drag law written on arrays: what `LayerDrag`'s per-foot floats must equal bit for bit."""
    trail = world.layout.spec
    seg = trail.segment_index(pos[:, 0])
    terrain = [world.catalogue[trail.segments[i].terrain] for i in seg]
    coef = np.array([t.layer_drag_nspm2 for t in terrain])
    layer = np.array([t.layer_height_m for t in terrain])
    top = trail.altitude(pos[:, 0]) + layer
    depth = np.clip(top - (pos[:, 2] - 0.02), 0.0, layer)
    force = -(coef * depth * depth / np.maximum(layer, 1e-6))[:, None] * ((pos - prev) / dt)
    force[:, 2] = 0.0
    return force if coef.any() else np.zeros((4, 3))


def test_layer_drag_is_the_array_drag_law_bit_for_bit(catalogue):
    from types import SimpleNamespace

    from semloco.terrain.drag import LayerDrag

    trail = TrailSpec("t", (Segment("asphalt", 2.0), Segment("deep_grass", 2.0, 5.0), Segment("mud", 2.0)))
    # the drag law alone, under a stand of one height: the stems' catch and patches
    # (tests/test_terrain_mechanisms.py) switched off
    no_catch = {
        name: dataclasses.replace(c, layer_catch_npm2=0.0, layer_height_spread=0.0)
        for name, c in catalogue.items()
    }
    world = TiledWorld.of_trail(trail, no_catch, textures=False)
    m = world.model
    drag = LayerDrag(world.layers, m, refresh_every=1)
    rng = np.random.default_rng(0)
    data = SimpleNamespace(xpos=np.zeros((m.nbody, 3)), xfrc_applied=np.zeros((m.nbody, 6)))
    prev = None
    for _ in range(300):
        pos = np.c_[rng.uniform(-0.5, 6.5, 4), rng.uniform(-1, 1, 4), rng.uniform(0.0, 0.3, 4)]
        data.xpos[drag.feet] = pos
        drag(m, data)
        want = np.zeros((4, 3)) if prev is None else _array_drag(world, pos, prev, m.opt.timestep)
        assert np.array_equal(data.xfrc_applied[drag.feet, :3], want)
        assert np.array_equal(drag.last_force_n, want)
        prev = pos
