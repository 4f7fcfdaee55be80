"""Fields: 2-D layouts of terrain classes, their ground, their streamed world and their drag."""

from types import SimpleNamespace

import numpy as np
import pytest

from semloco.terrain import load_catalogue
from semloco.terrain.drag import FOOT_RADIUS_M, LayerDrag
from semloco.terrain.field import field_from_mapping, generate_field, list_fields, load_field
from semloco.terrain.field_heights import FieldHeights
from semloco.terrain.layouts import FieldWorldConfig
from semloco.terrain.world import TiledWorld


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


def _field(**change):
    data = {
        "size_m": [8.0, 4.0],
        "cell_m": 2.0,
        "default": "grass",
        "start": [1.0, 1.0],
        "goal": [7.0, 3.0],
    }
    data.update(change)
    return field_from_mapping("t", data)


def test_a_field_paints_its_default_then_its_grid_then_its_regions_in_order():
    field = _field(
        grid=["a...", "..r."],
        legend={"a": "asphalt", "r": "rock"},
        region=[
            {"terrain": "mud", "polygon": [[4.0, 0.0], [8.0, 0.0], [8.0, 2.0], [4.0, 2.0]]},
            {"terrain": "deep_grass", "polygon": [[6.0, 0.0], [8.0, 0.0], [8.0, 4.0], [6.0, 4.0]]},
        ],
    )
    # rows from y = 0 upwards; the grid's first string is the top row (y 2–4)
    assert field.cells == (
        ("grass", "grass", "mud", "deep_grass"),
        ("asphalt", "grass", "grass", "deep_grass"),
    )
    assert field.regions == ((-1, -1, 0, 1), (2, -1, -1, 1))
    assert field.terrains() == ["grass", "mud", "deep_grass", "asphalt"]
    assert field.size_m == (8.0, 4.0) and field.shape == (2, 4)
    assert field.terrain_at(1.0, 3.0) == "asphalt" and field.terrain_at(5.0, 1.0) == "mud"
    assert field.terrain_at(-3.0, 1.0) == "grass"  # outside: the nearest edge cell


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"size_m": [7.0, 4.0]}, "whole multiples of cell_m"),
        ({"colour": "red"}, "unknown field keys"),
        ({"start": [0.2, 1.0]}, "start .* must lie 0.5 m inside"),
        ({"goal": [7.0]}, "goal must be two numbers"),
        ({"grid": ["a...", "...."], "legend": {}}, "grid character 'a'"),
        ({"grid": ["...", "...."]}, "grid row 1 has 3 cells"),
        ({"legend": {"a": "asphalt"}}, "legend given without a grid"),
        ({"region": [{"terrain": "mud", "polygon": [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]}]}, "holds no cell"),
        ({"region": [{"terrain": "mud"}]}, "needs terrain and polygon"),
        ({"cell_m": 0.1, "size_m": [8.0, 4.0]}, "cell_m must be within"),
    ],
)
def test_a_malformed_field_is_refused_with_its_problem_named(change, message):
    with pytest.raises(ValueError, match=message):
        _field(**change)


def test_a_field_with_a_class_the_catalogue_lacks_is_refused(catalogue):
    with pytest.raises(ValueError, match=r"unknown terrain\(s\) \['lava'\]"):
        _field(default="lava").validate(catalogue)
    with pytest.raises(ValueError, match=r"unknown field .nowhere.; known fields: .*road_around_deep_grass"):
        load_field("nowhere")


def test_every_shipped_field_loads_with_start_and_goal_apart(catalogue):
    names = list_fields()
    assert {"road_around_deep_grass", "asphalt_beside_rock", "open_meadow"} <= set(names)
    for name in names:
        field = load_field(name, catalogue)
        assert np.hypot(*np.subtract(field.goal_xy_m, field.start_xy_m)) > 10.0, name


def test_a_generated_field_repeats_for_its_seed_and_keeps_the_start_on_its_base_class():
    a, b = generate_field(3, ["grass", "mud", "asphalt"]), generate_field(3, ["grass", "mud", "asphalt"])
    assert a == b and a.cells != generate_field(4, ["grass", "mud", "asphalt"]).cells
    assert a.terrain_at(*a.start_xy_m) == "grass" and a.terrain_at(*a.goal_xy_m) == "grass"
    assert set(a.terrains()) <= {"grass", "mud", "asphalt"}


def test_field_ground_fades_to_level_where_the_class_changes_and_nowhere_else(catalogue):
    field = _field(region=[{"terrain": "rock", "polygon": [[4.0, 0.0], [8.0, 0.0], [8.0, 4.0], [4.0, 4.0]]}])
    heights = FieldHeights(field, catalogue, seed=7)
    x = np.linspace(0.5, 7.5, 7001)  # 1 mm apart, across the grass | rock edge at x = 4
    z = heights(x, np.full_like(x, 1.3))
    assert heights(np.array([4.0]), np.array([1.3]))[0] == 0.0
    assert np.abs(np.diff(z)).max() < 2e-3  # continuous across the change
    rock = np.abs(z[(x > 4.5) & (x < 7.5)])
    assert rock.max() > 0.01  # the rock's bumps inside the class
    # along the whole class change the ground is level; between two grass cells it is not
    y = np.linspace(0.5, 3.5, 301)
    assert np.all(heights(np.full_like(y, 4.0), y) == 0.0)
    assert np.count_nonzero(heights(np.full_like(y, 2.0), y)) == y.size


def test_the_window_holds_the_field_tiles_around_the_robot_with_their_class_grip_and_ground(catalogue):
    field = load_field("road_around_deep_grass", catalogue)
    world = TiledWorld.of_field(field, catalogue, seed=3, textures=False)
    cfg, m = world.layout.config, world.model
    placed = {t for t in world.tile_keys if t is not None}
    iy, ix = int(field.start_xy_m[1] // cfg.tile_m), int(field.start_xy_m[0] // cfg.tile_m)
    r = cfg.tiles_across // 2
    nty, ntx = world.layout.tiles_shape

    def window(cy, cx):  # the tiles of the field within r of the centre tile
        rows, cols = range(max(cy - r, 0), min(cy + r + 1, nty)), range(max(cx - r, 0), min(cx + r + 1, ntx))
        return {(j, i) for j in rows for i in cols}

    assert placed == window(iy, ix)
    for slot, key in enumerate(world.tile_keys):
        body, geom = world.tile_bodies[slot], world.tile_geoms[slot]
        if key is None:
            assert m.body_pos[body][2] < -10.0  # parked
            continue
        j, i = key
        cx, cy = (i + 0.5) * cfg.tile_m, (j + 0.5) * cfg.tile_m
        np.testing.assert_allclose(m.body_pos[body][:2], [cx, cy])
        cls = world.terrain_at(cx, cy)
        assert world.geom_labels[geom] == cls.rugd_id
        assert m.geom_friction[geom][0] == pytest.approx(world.grip_at(cx, cy)[0])
        hf = world.tile_hfields[slot]
        data = m.hfield_data[m.hfield_adr[hf] : m.hfield_adr[hf] + cfg.samples**2]
        ground = data * cfg.elevation_m + m.body_pos[body][2]
        np.testing.assert_allclose(ground, world.layout.tile_heights((j, i)).ravel(), atol=1e-6)
    assert not world.update(*field.start_xy_m)  # same tile: nothing to rewrite
    versions = world.hfield_versions.copy()
    assert world.update(field.start_xy_m[0], field.start_xy_m[1] + cfg.tile_m)
    moved = {t for t in world.tile_keys if t is not None}
    assert moved == window(iy + 1, ix)
    assert (world.hfield_versions - versions).sum() == len(moved - placed)  # only the new row written


def test_a_field_cell_that_is_not_a_whole_number_of_tiles_is_refused(catalogue):
    with pytest.raises(ValueError, match="whole number of tiles"):
        TiledWorld.of_field(
            _field(), catalogue, config=FieldWorldConfig(tile_m=1.5, resolution_m=0.05), textures=False
        )
    with pytest.raises(ValueError, match="tiles_across must be odd"):
        FieldWorldConfig(tiles_across=4)


def test_the_layer_drag_on_a_field_acts_in_vegetation_cells_only(catalogue):
    field = _field(
        default="asphalt",
        region=[{"terrain": "deep_grass", "polygon": [[4.0, 2.0], [8.0, 2.0], [8.0, 4.0], [4.0, 4.0]]}],
    )
    world = TiledWorld.of_field(field, catalogue, textures=False)
    m = world.model
    data = SimpleNamespace(xpos=np.zeros((m.nbody, 3)), xfrc_applied=np.zeros((m.nbody, 6)))
    drag = LayerDrag(world.layers, m, refresh_every=1)
    height = catalogue["deep_grass"].layer_height_m

    def sweep(y_m):
        forces = []
        for x in (5.0, 5.02, 5.04):  # foot 0 sweeps along x, low in the layer; the others stand
            data.xpos[drag.feet] = [[x, y_m, 0.3 * height + FOOT_RADIUS_M]] + [[1.0, 1.0, 0.5]] * 3
            drag(m, data)
            forces.append(data.xfrc_applied[drag.feet[0], :3].copy())
        return np.array(forces)

    assert np.all(sweep(1.0) == 0.0)  # asphalt: no layer
    in_grass = sweep(3.0)
    assert in_grass[-1, 0] < 0.0 and np.all(in_grass[:, 2] == 0.0)  # held back, never lifted


def test_render_field_draws_the_map_and_the_camera_views_of_the_robot_standing_there(tmp_path, capsys):
    from semloco.cli import main
    from semloco.imageio import read_image

    out = tmp_path / "field.png"
    assert main(["render", "--field", "open_meadow", "--x", "10", "--y", "6", "--out", str(out)]) == 0
    assert out.is_file() and out.with_suffix(".svg").is_file()
    assert read_image(out).shape[1] > 800  # map above, chase and camera views below
    assert main(["render", "--field", "open_meadow", "--x", "0.1", "--out", str(out)]) == 2
    assert "must lie 0.5 m inside field 'open_meadow'" in capsys.readouterr().err
    assert main(["render", "--trail", "falls_rock", "--y", "1", "--out", str(out)]) == 2
    assert "give --field" in capsys.readouterr().err


def test_a_field_map_draws_each_class_a_legend_entry_and_each_path_a_line():
    from semloco.bench.figures.fields import field_map_figure

    field = load_field("road_around_deep_grass")
    path = np.array([[3.0, 14.0], [3.0, 2.0], [37.0, 2.0], [37.0, 14.0]])
    fig = field_map_figure(
        field, paths={"by the road": path}, views=[("camera", np.zeros((24, 42, 3), np.uint8))]
    )
    ax = fig.subfigs[0].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [*field.terrains(), "start", "goal", "by the road"]
    assert set(field.terrains()) == {"grass", "asphalt", "deep_grass"}
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "by the road")
    np.testing.assert_array_equal(line.get_xydata(), path)
