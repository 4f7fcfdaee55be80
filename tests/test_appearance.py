"""The looks of the world: ranges as data, a held-out range disjoint from training, scenes whose
physics is the same under every look, and the camera's imaging."""

import math

import numpy as np
import pytest

from semloco.envs import EnvConfig, make_terrain_env
from semloco.envs.looks import CAMERA_KEYS, SCENE_KEYS, draw_look, load_look_ranges, looks_key
from semloco.sensors.imaging import EXPOSURE_TARGET, CameraImaging, ImagingConfig
from semloco.terrain.appearance import WorldLook, temperature_rgb
from semloco.terrain.catalogue import load_catalogue
from semloco.terrain.texture import MOODS, make_texture, turn_hue

SHORT = "mixed_short"


def _drawn(look, imaging, key):
    if key == "hue_shift_deg":
        return list(look.hue_shifts_deg)
    source = imaging if key in CAMERA_KEYS else look
    return [float(getattr(source, key))]


def test_a_world_walks_the_same_under_every_look():
    states = {}
    for looks in ("plain", "train", "heldout"):
        env = make_terrain_env(trail=SHORT, terrain_seed=2_000_000_005, looks=looks, image_size=(64, 48))
        obs, _ = env.reset(seed=3)
        for _ in range(2):
            obs, *_ = env.step(np.array([0.7, 0.0]))
        states[looks] = (
            env.robot.data.qpos.copy(),
            env.robot.data.qvel.copy(),
            obs["proprio"].copy(),
            obs["image"],
        )
        env.close()
    plain = states["plain"]
    for looks in ("train", "heldout"):
        other = states[looks]
        for a, b in zip(plain[:3], other[:3], strict=True):
            np.testing.assert_array_equal(a, b)
        assert np.abs(plain[3].astype(int) - other[3].astype(int)).mean() > 5  # and it looks different


def test_the_label_image_is_the_same_under_every_look_but_where_trees_stand_and_patches_lie():
    from semloco.terrain.rugd import RUGD_TREE

    labels = []
    for looks in ("plain", "heldout"):
        env = make_terrain_env(trail=SHORT, terrain_seed=2_000_000_006, looks=looks, image_size=(96, 64))
        env.reset(seed=0)
        labels.append(env.backend.frame(labels=True).labels)
        if looks == "heldout":  # the same view with the seams' patches parked
            import mujoco

            env.world.model.geom_pos[env.world.seams.geoms, 2] = -60.0
            mujoco.mj_kinematics(env.world.model, env.robot.data)
            labels.append(env.backend.frame(labels=True).labels)
        env.close()
    plain, heldout, bare = labels
    trees = bare == RUGD_TREE
    assert not (plain == RUGD_TREE).any()
    np.testing.assert_array_equal(plain[~trees], bare[~trees])
    patched = heldout != bare
    assert set(np.unique(heldout[patched])) <= set(np.unique(plain))  # a patch shows a class of the trail


def test_where_two_classes_meet_each_spills_over_the_seam_and_is_labelled_as_what_it_shows():
    from semloco.terrain.layouts import TrailLayout
    from semloco.terrain.seams import REACH_M
    from semloco.terrain.trail import Segment, TrailSpec
    from semloco.terrain.world import TiledWorld

    catalogue = load_catalogue()
    trail = TrailSpec("seam", (Segment("grass", 6.0), Segment("asphalt", 6.0)))
    look = WorldLook(50.0, 0.0, 5500.0, 0.7, 0.3, 40.0, ("fresh",), seam_patches_per_m=10.0)
    world = TiledWorld(TrailLayout(trail, catalogue, 4), textures=False, look=look)
    world.reset(6.0, 0.0)
    m, g = world.model, world.seams.geoms
    placed = g[m.geom_pos[g, 2] > -50.0]
    assert len(placed) >= 20  # 10 per metre over the trail's 4 m width, Poisson
    assert (m.geom_contype[g] == 0).all() and (m.geom_conaffinity[g] == 0).all()
    seam_x = 6.0  # the 0.5 m tiles' edge where grass ends
    x = m.geom_pos[placed, 0]
    assert (np.abs(x - seam_x) <= REACH_M + 1e-9).all()
    grass, asphalt = catalogue["grass"].rugd_id, catalogue["asphalt"].rugd_id
    # on the grass side a patch shows asphalt, on the asphalt side grass
    assert (world.geom_labels[placed[x < seam_x]] == asphalt).all()
    assert (world.geom_labels[placed[x > seam_x]] == grass).all()
    before = m.geom_pos[placed].copy()
    world.reset(30.0, 0.0)  # away (the seam out of the window) and back: the same patches
    world.reset(6.0, 0.0)
    np.testing.assert_array_equal(m.geom_pos[placed], before)


def test_a_field_has_a_seam_wherever_neighbouring_tiles_differ():
    from semloco.terrain.field import load_field
    from semloco.terrain.layouts import FieldLayout

    layout = FieldLayout(load_field("road_around_deep_grass"), load_catalogue(), 0)
    tiles = layout.window_tiles(layout.window(*layout.start_xy_m))
    seams = layout.seams(tiles)
    have = set(tiles)
    differing = sum(
        1
        for iy, ix in tiles
        for n in ((iy, ix + 1), (iy + 1, ix))
        if n in have and layout.tile_look(n)[0] != layout.tile_look((iy, ix))[0]
    )
    assert len(seams) == differing > 0
    for s in seams:
        assert layout.tile_look(s.a)[0] != layout.tile_look(s.b)[0]
        assert math.dist(s.start, s.end) == pytest.approx(layout.config.tile_m)


def test_held_out_looks_differ_from_every_training_look_in_every_drawn_setting():
    ranges = load_look_ranges()
    for seed in range(25):
        look, imaging = draw_look("heldout", seed)
        assert not set(look.moods) & set(ranges["train"].moods)
        for key in (*SCENE_KEYS, *CAMERA_KEYS):
            if key == "sun_azimuth_deg":  # the one shared setting (envs/appearance.toml [shared])
                continue
            for value in _drawn(look, imaging, key):
                if key == "jpeg_quality":  # drawn, then rounded to a whole quality
                    value = float(value)
                inside_heldout = any(
                    lo - 0.5 <= value <= hi + 0.5 for lo, hi in ranges["heldout"].intervals[key]
                )
                inside_train = any(lo < value < hi for lo, hi in ranges["train"].intervals[key])
                assert inside_heldout and not inside_train, (key, value)


def test_a_look_is_fixed_by_its_terrain_seed_and_its_range():
    assert draw_look("train", 7) == draw_look("train", 7)
    assert draw_look("train", 7) != draw_look("train", 8)
    assert draw_look("train", 7)[0].sun_elevation_deg != draw_look("heldout", 7)[0].sun_elevation_deg
    assert draw_look("plain", 7) == (None, None)


def test_an_appearance_file_whose_held_out_range_meets_training_is_refused_by_the_setting(tmp_path):
    from semloco.envs.looks import default_appearance_path

    text = default_appearance_path().read_text()
    bad = tmp_path / "appearance.toml"
    bad.write_text(text.replace("noise_sigma = [[4.0, 7.0]]", "noise_sigma = [[2.5, 7.0]]"))
    with pytest.raises(ValueError, match="noise_sigma"):
        load_look_ranges(bad)
    missing = tmp_path / "missing_key.toml"
    missing.write_text(text.replace("jpeg_quality = [[45.0, 65.0]]\n", ""))
    with pytest.raises(ValueError, match="jpeg_quality"):
        load_look_ranges(missing)
    with pytest.raises(ValueError, match="looks must be one of"):
        EnvConfig(looks="dusk")


def test_a_stored_result_key_names_the_range_and_the_ranges_contents(tmp_path):
    from semloco.envs.looks import default_appearance_path

    assert looks_key("plain") == "plain"
    shipped = looks_key("heldout")
    assert shipped.startswith("heldout:")
    text = default_appearance_path().read_text()
    commented = tmp_path / "commented.toml"
    commented.write_text("# a comment changes nothing\n" + text)
    changed = tmp_path / "changed.toml"
    changed.write_text(text.replace("noise_sigma = [[4.0, 7.0]]", "noise_sigma = [[4.0, 8.0]]"))
    assert looks_key("heldout", commented) == shipped
    assert looks_key("heldout", changed) != shipped


def test_on_a_robot_the_looks_are_refused():
    with pytest.raises(ValueError, match="looks"):
        make_terrain_env(robot="udp://127.0.0.1:9", looks="heldout")


def test_every_mood_changes_a_texture_deterministically_and_an_unknown_one_is_refused():
    spec = load_catalogue()["grass"].texture
    plain = make_texture(spec, 3, 64)
    for mood in MOODS:
        img = make_texture(spec, 3, 64, mood)
        np.testing.assert_array_equal(img, make_texture(spec, 3, 64, mood))
        assert (mood == "fresh") == np.array_equal(img, plain), mood
    with pytest.raises(ValueError, match="mood"):
        make_texture(spec, 3, 64, "snowy")


def test_a_hue_turn_keeps_grey_grey_and_turns_colour():
    grey = np.full((2, 2, 3), 128.0)
    np.testing.assert_allclose(turn_hue(grey, 40), grey, atol=1e-9)
    red = np.array([[[200.0, 40.0, 40.0]]])
    turned = turn_hue(red, 120)
    assert turned[0, 0, 1] > turned[0, 0, 0]  # red turns towards green
    assert math.isclose(turned.sum(), red.sum(), rel_tol=1e-9)


def test_sunlight_is_warm_when_low_and_cool_under_overcast():
    low, noon, overcast = temperature_rgb(3500), temperature_rgb(6500), temperature_rgb(8000)
    np.testing.assert_allclose(noon, 1.0, atol=1e-9)
    assert low[0] > low[2] and overcast[2] > overcast[0]
    with pytest.raises(ValueError, match="sun_elevation_deg"):
        WorldLook(0.0, 0.0, 5000, 0.5, 0.3, 30.0, ("fresh",))


def test_auto_exposure_brings_a_dark_scene_towards_its_target():
    imaging = CameraImaging(ImagingConfig(noise_sigma=0.0, jpeg_quality=None))
    dark = np.full((48, 64, 3), 40, np.uint8)
    means = [imaging.apply(dark).mean() / 255 for _ in range(15)]
    assert means[0] < means[3] < means[-1]
    assert abs(means[-1] - EXPOSURE_TARGET) < 0.03


def test_noise_grows_with_read_noise_and_the_signal():
    flat = np.full((120, 160, 3), 100, np.uint8)
    cfg = ImagingConfig(
        noise_sigma=4.0, jpeg_quality=None, exposure_ev=math.log2(100 / 255 / EXPOSURE_TARGET)
    )
    out = CameraImaging(cfg, np.random.default_rng(0)).apply(flat).astype(float)
    expected = 4.0 * math.sqrt(1 + 100 / 255)
    assert abs(out.std() - expected) / expected < 0.1


def test_motion_blur_streaks_an_edge_by_the_ground_speed_and_not_at_rest():
    edge = np.zeros((120, 160, 3), np.uint8)
    edge[60:] = 200  # dark above, bright below
    cfg = ImagingConfig(noise_sigma=0.0, jpeg_quality=None, exposure_ms=12.0)
    still = CameraImaging(cfg).apply(edge)
    moving = CameraImaging(cfg).apply(edge, speed_mps=1.5)

    def ramp(img):  # rows strictly between the dark and the bright level
        col = img[:, 80, 1].astype(int)
        return int(((col > col.min()) & (col < col.max())).sum())

    assert ramp(still) == 0
    assert abs(ramp(moving) - cfg.blur_px(1.5, 120)) <= 1.5


def test_stronger_compression_loses_more_of_a_textured_frame():
    rng = np.random.default_rng(1)
    frame = rng.integers(0, 255, (64, 96, 3)).astype(np.uint8)

    def error(quality):
        cfg = ImagingConfig(
            noise_sigma=0.0, jpeg_quality=quality, exposure_ev=math.log2(frame.mean() / 255 / EXPOSURE_TARGET)
        )
        return np.abs(CameraImaging(cfg).apply(frame).astype(int) - frame).mean()

    assert error(20) > error(90) > 0
    with pytest.raises(ValueError, match="jpeg_quality"):
        ImagingConfig(jpeg_quality=0)


def test_runs_under_a_range_of_looks_are_keyed_and_stored_apart_and_plain_keys_stand(tmp_path, monkeypatch):
    from pathlib import Path

    from semloco.bench.runner import spec_fields
    from semloco.bench.trail import TrailRun, run_trail_bench
    from semloco.bench.trail_report import format_trail

    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "examples"))
    plain = TrailRun("fixed-slow", "mixed_short", 0)
    assert "looks" not in spec_fields(plain)  # runs stored before the looks existed are reused
    heldout = TrailRun("fixed-slow", "mixed_short", 0, looks=looks_key("heldout"))
    assert spec_fields(heldout)["looks"] == looks_key("heldout") and heldout.slug == plain.slug.replace(
        "-seed0", "-heldout-seed0"
    )
    colour = "semloco_examples.colour_rule:make"
    for looks in ("heldout", "plain"):
        report = run_trail_bench([colour], "mixed_short", 1, out=tmp_path, max_episode_s=2.0, looks=looks)
        assert report.looks == (None if looks == "plain" else looks)
        assert ("under the held-out looks" in format_trail(report)) == (looks == "heldout")
    stored = sorted(p.name for p in (tmp_path / "runs").glob("*.json"))
    assert len(stored) == 2 and sum("-heldout-" in name for name in stored) == 1


def test_the_looks_bench_trains_on_training_looks_and_tests_on_both():
    from semloco.bench.looks import run_looks

    report = run_looks(
        renders_per_class=3, train_seeds=2, test_seeds=1, image_size=(106, 60), looks="heldout"
    )
    assert report["trained_on_looks"] == "train" and list(report["accuracy_by_looks"]) == ["train", "heldout"]
    assert report["accuracy"] == report["accuracy_by_looks"]["heldout"]
    assert report["test_renders"] == len(report["classes"])


def test_demonstrations_keep_their_looks_and_no_policy_trains_on_held_out_ones(tmp_path):
    from semloco.demos.collect import collect, writer_looks
    from semloco.demos.dataset import DatasetError
    from semloco.training.bc import TrainConfig, train_speed_policy

    folder = tmp_path / "heldout"
    collect(folder, [SHORT], 2, image_size=(64, 48), labels=False, progress=False, looks="heldout")
    assert writer_looks(folder) == "heldout"
    with pytest.raises(ValueError, match="recorded under the 'heldout' looks"):
        collect(folder, [SHORT], 4, image_size=(64, 48), labels=False, progress=False, looks="train")
    with pytest.raises(DatasetError, match="held-out looks"):
        train_speed_policy(folder, tmp_path / "p.pt", TrainConfig(epochs=1), device="cpu", progress=False)


def test_the_contact_sheet_shows_every_class_and_each_transition_under_each_look():
    from semloco.bench.figures import contact_sheet_figure
    from semloco.bench.looks import contact_sheet_frames

    frames, titles = contact_sheet_frames(
        (("plain", 1), ("heldout", 1)), names=["grass", "asphalt"], image_size=(64, 48), seams=1
    )
    assert list(frames) == ["grass", "asphalt", "grass → asphalt"]
    assert titles == ["plain (seed 1)", "heldout, seed 1"]
    assert all(len(row) == 2 and row[0].shape == (48, 64, 3) for row in frames.values())
    grass, asphalt = (frames[n][0].astype(int) for n in ("grass", "asphalt"))
    assert np.abs(grass - asphalt).mean() > 5
    fig = contact_sheet_figure(frames, titles)
    assert len(fig.axes) == 6
