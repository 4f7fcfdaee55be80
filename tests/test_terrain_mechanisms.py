"""Terrain mechanisms behind the paper's failure causes: friction patches and stems that catch
a foot swung below the top of the vegetation."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from semloco.resources import data_path
from semloco.terrain import Segment, TrailSpec, load_catalogue
from semloco.terrain.catalogue import OPTIONAL_KEYS
from semloco.terrain.catalogue import load_catalogue as load_catalogue_file
from semloco.terrain.drag import FOOT_RADIUS_M, TREAD_BAND_M, LayerDrag
from semloco.terrain.heights import TerrainHeights, patch_layer_height, tile_friction
from semloco.terrain.world import TiledWorld


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


def test_tile_friction_varies_by_tile_within_the_spread_and_repeats_for_a_seed(catalogue):
    rock = dataclasses.replace(catalogue["rock"], friction=0.6, friction_spread=0.5)
    values = [tile_friction(rock, 7, tile) for tile in range(200)]
    assert min(values) >= 0.3 and max(values) <= 0.6
    assert np.std(values) > 0.05  # patches differ
    assert values == [tile_friction(rock, 7, tile) for tile in range(200)]
    assert values != [tile_friction(rock, 8, tile) for tile in range(200)]
    flat = dataclasses.replace(rock, friction_spread=0.0)
    assert {tile_friction(flat, 7, tile) for tile in range(20)} == {0.6}


def test_a_world_writes_each_tiles_own_friction(catalogue):
    cat = dict(catalogue, rock=dataclasses.replace(catalogue["rock"], friction_spread=0.5))
    world = TiledWorld.of_trail(TrailSpec("r", (Segment("rock", 20.0),)), cat, seed=3, textures=False)
    held = [slot for slot, t in enumerate(world.tile_keys) if t is not None]
    got = world.model.geom_friction[world.tile_geoms[held], 0]
    want = [tile_friction(cat["rock"], 3, world.tile_keys[slot]) for slot in held]
    np.testing.assert_allclose(got, want)


def test_patch_layer_heights_fall_below_the_full_stand_by_up_to_the_spread(catalogue):
    grass = dataclasses.replace(catalogue["deep_grass"], layer_height_m=0.14, layer_height_spread=0.25)
    heights = np.array([patch_layer_height(grass, 7, patch) for patch in range(400)])
    assert heights.min() >= 0.14 * 0.75 and heights.max() <= 0.14  # the class's height is the tallest
    assert abs(heights.mean() - 0.14 * (1 - 0.25 / 2)) < 0.003
    assert heights.std() > 0.005
    assert list(heights) == [patch_layer_height(grass, 7, patch) for patch in range(400)]
    assert list(heights) != [patch_layer_height(grass, 8, patch) for patch in range(400)]
    even = dataclasses.replace(grass, layer_height_spread=0.0)
    assert {patch_layer_height(even, 7, patch) for patch in range(20)} == {0.14}


def test_a_trail_layer_follows_each_patchs_height_and_the_slope(catalogue):
    grass = dataclasses.replace(catalogue["deep_grass"], layer_height_spread=0.3)
    cat = dict(catalogue, deep_grass=grass)
    trail = TrailSpec("g", (Segment("asphalt", 2.2), Segment("deep_grass", 5.0, slope_deg=5.0)))
    world = TiledWorld.of_trail(trail, cat, seed=4, textures=False)
    layers = world.layers
    starts, tops = layers.x_starts_m, layers.table[0, :, 1]
    # the asphalt segment, then deep grass from 2.2 m cut at every 0.5 m patch edge to 7.2 m
    np.testing.assert_allclose(starts, [0.0, 2.2, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0])
    assert tops[0] == 0.0
    want = [patch_layer_height(grass, 4, int(np.floor(x / 0.5 + 1e-9))) for x in starts[1:]]
    np.testing.assert_allclose(tops[1:], want)
    rise = np.tan(np.radians(5.0))
    np.testing.assert_allclose(layers.table[0, 1:, 3], (starts[1:] - 2.2) * rise, atol=1e-12)
    flat = dict(catalogue, deep_grass=dataclasses.replace(grass, layer_height_spread=0.0))
    even = TiledWorld.of_trail(trail, flat, seed=4, textures=False).layers
    np.testing.assert_allclose(even.x_starts_m, [0.0, 2.2])  # no spread: one cell a segment


def test_a_fixed_low_swing_is_caught_on_tall_patches_and_free_over_short_ones(catalogue):
    grass = dataclasses.replace(
        catalogue["deep_grass"], layer_height_m=0.14, layer_drag_nspm2=0.0, layer_catch_npm2=10000.0,
        layer_height_spread=0.3,
    )  # fmt: skip
    cat = dict(catalogue, deep_grass=grass)
    world = TiledWorld.of_trail(TrailSpec("g", (Segment("deep_grass", 30.0),)), cat, seed=2, textures=False)
    m = world.model
    data = SimpleNamespace(xpos=np.zeros((m.nbody, 3)), xfrc_applied=np.zeros((m.nbody, 6)))
    drag = LayerDrag(world.layers, m, refresh_every=1)
    caught = []
    for tile in range(4, 56):  # one short sweep in the middle of each patch, its bottom at 0.12 m
        x0 = tile * 0.5 + 0.2
        force = _sweep(drag, m, data, [(x0, 0.0), (x0 + 0.02, 0.12), (x0 + 0.08, 0.12)])[-1, 0]
        caught.append(force < 0.0)
        assert caught[-1] == (patch_layer_height(grass, 2, tile) > 0.12)  # its top above the foot
    assert 0 < sum(caught) < len(caught)  # a rate, not a wall


def test_a_field_layer_varies_patch_by_patch(catalogue):
    from semloco.terrain.field import FieldSpec

    grass = dataclasses.replace(catalogue["deep_grass"], layer_height_spread=0.3)
    field = FieldSpec("f", 2.0, (("deep_grass", "asphalt"),), (1.0, 1.0), (3.0, 1.0))
    world = TiledWorld.of_field(field, dict(catalogue, deep_grass=grass), seed=5, textures=False)
    table = world.layers.table
    ntx = table.shape[1]
    grass_tiles = [(iy, ix) for iy in range(table.shape[0]) for ix in range(ntx) if table[iy, ix, 0] > 0]
    assert len(grass_tiles) == 16 and all(ix * 0.5 < 2.0 for _, ix in grass_tiles)  # 2 × 2 m of 0.5 m patches
    got = [table[iy, ix, 1] for iy, ix in grass_tiles]
    np.testing.assert_allclose(got, [patch_layer_height(grass, 5, iy * ntx + ix) for iy, ix in grass_tiles])
    assert len(set(got)) > 1


def test_a_catalogue_without_the_optional_keys_loads_with_them_off(tmp_path):
    text = (data_path("envs") / "terrains.toml").read_text()
    lines = [ln for ln in text.splitlines() if ln.split("=")[0].strip() not in OPTIONAL_KEYS]
    path = tmp_path / "old.toml"
    path.write_text("\n".join(lines) + "\n")
    old = load_catalogue_file(path)
    assert all(c.friction_spread == 0.0 and c.layer_catch_npm2 == 0.0 for c in old.values())


def _grass_drag(catalogue, catch_npm2):
    grass = dataclasses.replace(
        catalogue["deep_grass"], layer_height_m=0.14, layer_drag_nspm2=0.0, layer_catch_npm2=catch_npm2
    )
    trail = TrailSpec("g", (Segment("deep_grass", 10.0),))
    world = TiledWorld.of_trail(trail, dict(catalogue, deep_grass=grass), textures=False)
    m = world.model
    data = SimpleNamespace(xpos=np.zeros((m.nbody, 3)), xfrc_applied=np.zeros((m.nbody, 6)))
    return LayerDrag(world.layers, m, refresh_every=1), m, data


def _sweep(drag, m, data, path):
    """Move foot 0 along ``path`` (x, bottom height) with the others standing; its forces."""
    forces = []
    for x, bottom in path:
        data.xpos[drag.feet] = [[x, 0.0, bottom + FOOT_RADIUS_M]] + [[2.0, 0.0, FOOT_RADIUS_M]] * 3
        drag(m, data)
        forces.append(data.xfrc_applied[drag.feet[0], :3].copy())
    return np.array(forces)


def test_stems_pull_a_foot_below_the_top_back_with_the_square_of_the_distance_swept(catalogue):
    drag, m, data = _grass_drag(catalogue, catch_npm2=10000.0)
    xs = np.linspace(5.0, 5.2, 21)
    low = _sweep(drag, m, data, [(5.0, 0.0)] + [(x, 0.10) for x in xs])  # lifts, then sweeps below the top
    swept = xs - xs[0]
    np.testing.assert_allclose(low[1:, 0], -10000.0 * swept * swept, atol=1e-9)
    assert np.all(low[:, 1:] == 0.0)


def test_a_foot_above_the_top_is_free_and_is_caught_afresh_below_it(catalogue):
    drag, m, data = _grass_drag(catalogue, catch_npm2=10000.0)
    path = [(5.0, 0.0), (5.05, 0.10), (5.10, 0.10), (5.15, 0.16), (5.20, 0.16), (5.25, 0.10), (5.30, 0.10)]
    force = _sweep(drag, m, data, path)[:, 0]
    assert force[2] == pytest.approx(-10000.0 * 0.05**2)
    assert force[3] == force[4] == 0.0  # over the top: shed
    assert force[5] == 0.0 and force[6] == pytest.approx(-10000.0 * 0.05**2)  # caught where it went in


def test_treading_the_ground_leaves_the_gathered_stems_behind(catalogue):
    drag, m, data = _grass_drag(catalogue, catch_npm2=10000.0)
    tread = 0.5 * TREAD_BAND_M
    path = [(4.9, tread), (5.0, 0.10), (5.1, 0.10), (5.1, tread), (5.2, 0.10)]
    force = _sweep(drag, m, data, path)[:, 0]
    assert force[2] == pytest.approx(-100.0)
    assert force[3] == 0.0 and force[4] == 0.0  # stood on them: the next sweep starts from there


def test_without_a_catch_a_foot_below_the_top_only_feels_the_drag(catalogue):
    drag, m, data = _grass_drag(catalogue, catch_npm2=0.0)
    force = _sweep(drag, m, data, [(4.9, 0.0), (5.0, 0.10), (5.1, 0.10), (5.2, 0.10)])
    assert np.all(force == 0.0)  # the class's drag is 0 here


def _rock_heights(catalogue, **change):
    rock = dataclasses.replace(catalogue["rock"], roughness_m=0.05, **change)
    trail = TrailSpec("r", (Segment("asphalt", 2.0), Segment("rock", 8.0)))
    heights = TerrainHeights(trail, dict(catalogue, rock=rock), seed=11)
    X, Y = np.meshgrid(np.linspace(2.5, 9.5, 400), np.linspace(-1.0, 1.0, 41))
    return heights(X, Y) - trail.altitude(X)


def test_stones_never_rise_above_the_class_stone_height(catalogue):
    free = _rock_heights(catalogue)
    capped = _rock_heights(catalogue, stone_height_m=0.06)
    assert free.max() > 0.1  # outliers the cap removes
    assert capped.max() <= 0.06
    low = free <= 0.0
    np.testing.assert_array_equal(capped[low], free[low])  # hollows are left as they were
    assert np.all(capped <= free)


def test_a_zero_stone_height_leaves_the_ground_bit_for_bit(catalogue):
    np.testing.assert_array_equal(_rock_heights(catalogue, stone_height_m=0.0), _rock_heights(catalogue))


def _cobbled(catalogue, seed=11, **cobbles):
    # from the shipped gravel with its cobble keys at their defaults (off), then ``cobbles``
    defaults = {
        f.name: f.default for f in dataclasses.fields(catalogue["gravel"]) if f.name.startswith("cobble_")
    }
    gravel = dataclasses.replace(catalogue["gravel"], roughness_m=0.0, **{**defaults, **cobbles})
    trail = TrailSpec("g", (Segment("gravel", 12.0),))
    heights = TerrainHeights(trail, dict(catalogue, gravel=gravel), seed=seed)
    X, Y = np.meshgrid(np.arange(0.5, 11.5, 0.01), np.arange(-1.0, 1.0, 0.01))
    return heights(X, Y) - trail.altitude(X)


COBBLES = {"cobble_height_m": 0.05, "cobble_radius_m": 0.12, "cobble_spacing_m": 0.6}


def test_cobbles_stand_one_per_cell_no_taller_than_the_class_allows_and_repeat_for_a_seed(catalogue):
    z = _cobbled(catalogue, **COBBLES)
    assert 0.04 < z.max() <= 0.05
    assert z.min() == 0.0  # flat ground between the stones
    covered = float(np.mean(z > 0.0))
    # one bell of radius 0.12 m per 0.6 m cell covers π·0.12²/0.6² ≈ 12.6 % (less where bells overlap)
    assert 0.09 < covered < 0.14
    np.testing.assert_array_equal(z, _cobbled(catalogue, **COBBLES))
    assert not np.array_equal(z, _cobbled(catalogue, seed=12, **COBBLES))


def test_a_class_without_cobbles_keeps_its_ground_bit_for_bit(catalogue):
    off = dict(COBBLES, cobble_height_m=0.0)
    np.testing.assert_array_equal(_cobbled(catalogue, **off), _cobbled(catalogue))


def test_cobbles_the_height_field_cannot_hold_or_wider_than_their_cell_are_refused(catalogue):
    from semloco.terrain.heights import check_resolved
    from semloco.terrain.layouts import WorldConfig

    with pytest.raises(ValueError, match="cobble_radius_m ≤ cobble_spacing_m"):
        dataclasses.replace(catalogue["gravel"], **dict(COBBLES, cobble_radius_m=0.8))
    small = dataclasses.replace(catalogue["gravel"], **dict(COBBLES, cobble_radius_m=0.05))
    with pytest.raises(ValueError, match=r"cobble_radius_m = 0\.05 is finer"):
        check_resolved(small, WorldConfig().resolution_y_m)
