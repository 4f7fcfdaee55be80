import json
import zipfile

import numpy as np
import pytest

from semloco.cli import main
from semloco.demos import (
    DatasetError,
    DemoDataset,
    DemonstratorConfig,
    DemoWriter,
    Frame,
    ScriptedDemonstrator,
)
from semloco.demos.dataset import FORMAT_VERSION, dataset_info
from semloco.demos.teleop import KEY_DOWN, KEY_LEFT, KEY_Q, KEY_SPACE, KEY_UP, TeleopCommand

W, H = 32, 24


def _frame(k: int, speed: float = 1.0, terrain: str = "grass") -> Frame:
    return Frame(
        image=np.full((H, W, 3), k % 255, np.uint8),
        labels=np.full((H, W), 3, np.uint8),
        speed_cmd_mps=speed,
        yaw_cmd_rps=0.0,
        proprio=np.zeros(38, np.float32),
        time_s=k / 3,
        x_m=0.3 * k,
        y_m=0.0,
        terrain=terrain,
        terrain_ahead=terrain,
        max_safe_speed_ahead_mps=1.25,
        segment=0,
    )


def test_writer_round_trips_frames_across_chunks(tmp_path):
    w = DemoWriter(tmp_path / "d", (W, H), chunk_frames=4)
    w.begin({"trail": "t", "walk_id": 0})
    for k in range(10):
        w.append(_frame(k, speed=0.5 + 0.1 * k, terrain="grass" if k < 5 else "rock"))
    w.close()
    ds = DemoDataset(tmp_path / "d")
    assert len(ds) == 10 and len(ds.paths) == 3
    data = ds.load(images=True)
    np.testing.assert_allclose(data["speed_cmd_mps"], 0.5 + 0.1 * np.arange(10), rtol=1e-6)
    assert list(data["terrain_ahead"][:6]) == ["grass"] * 5 + ["rock"]
    assert data["image"].shape == (10, H, W, 3) and data["labels"].shape == (10, H, W)
    info = dataset_info(tmp_path / "d")
    assert info["frames"] == 10 and info["terrain_mix"] == {"grass": 5, "rock": 5}
    assert sum(info["speed_histogram"].values()) == 10
    picked = ds.select(np.array([1, 6]), keys=("speed_cmd_mps",))
    np.testing.assert_allclose(picked["speed_cmd_mps"], [0.6, 1.1], rtol=1e-6)
    with pytest.raises(ValueError, match="keys="):
        ds.select(("image", "labels"))  # fields passed where the frame numbers go


def test_a_crash_loses_only_the_chunk_being_recorded(tmp_path):
    w = DemoWriter(tmp_path / "d", (W, H), chunk_frames=4)
    w.begin({"walk_id": 0})
    for k in range(6):  # one chunk written, two frames buffered when the "crash" happens
        w.append(_frame(k))
    (tmp_path / "d" / "episodes" / "ep_000001.tmp999.npz").write_bytes(b"half a file")
    assert len(DemoDataset(tmp_path / "d")) == 4  # readers never see the unfinished file
    w2 = DemoWriter(tmp_path / "d", (W, H), chunk_frames=4)  # a new run resumes the folder
    assert not list((tmp_path / "d" / "episodes").glob("*.tmp*"))
    w2.begin({"walk_id": 1})
    w2.append(_frame(0))
    w2.close()
    assert len(DemoDataset(tmp_path / "d")) == 5


def test_bad_folders_and_chunks_are_named(tmp_path):
    with pytest.raises(DatasetError, match="no such demonstration folder"):
        DemoDataset(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match=r"no dataset\.json"):
        DemoDataset(tmp_path / "empty")
    DemoWriter(tmp_path / "noframes", (W, H))
    with pytest.raises(DatasetError, match="holds no frames"):
        DemoDataset(tmp_path / "noframes")
    w = DemoWriter(tmp_path / "d", (W, H))
    with pytest.raises(DatasetError, match=r"\(24, 32, 3\) uint8"):
        w.append(Frame(**{**_frame(0).__dict__, "image": np.zeros((10, 10, 3), np.uint8)}))
    w.begin({})
    w.append(_frame(0))
    w.close()
    chunk = DemoDataset(tmp_path / "d").paths[0]
    chunk.write_bytes(chunk.read_bytes()[:100])
    with pytest.raises(DatasetError, match="corrupt chunk"):
        DemoDataset(tmp_path / "d").load()
    header = tmp_path / "d" / "dataset.json"
    header.write_text(json.dumps({**json.loads(header.read_text()), "format_version": FORMAT_VERSION + 1}))
    with pytest.raises(DatasetError, match="format_version"):
        DemoDataset(tmp_path / "d")
    with pytest.raises(DatasetError, match="cannot append"):
        DemoWriter(tmp_path / "noframes", (64, 48))
    assert zipfile  # chunks are zip files (npz)


def test_scripted_demonstrator_is_careful_late_and_seeded():
    safe = lambda x: 1.5 if x < 10 else 0.75  # noqa: E731
    cfg = DemonstratorConfig(
        caution=0.8, noise_mps=0.0, drift_mps=0.0, over_caution_rate_hz=0.0, reaction_delay_s=0.99
    )
    demo = ScriptedDemonstrator(safe, dt_s=0.33, config=cfg, look_ahead_m=1.0, seed=0)
    speeds = [demo(x, 0.0, 0.0)[0] for x in np.arange(0, 20, 0.5)]
    assert speeds[0] == pytest.approx(0.8 * 1.5)
    assert speeds[-1] == pytest.approx(0.8 * 0.75)
    first_slow = next(i for i, v in enumerate(speeds) if v < 1.2 - 1e-9)
    assert first_slow == 18 + 3  # the ground ahead changes at x = 9 m (index 18); 3 skill periods late
    noisy = DemonstratorConfig()
    a = [ScriptedDemonstrator(safe, 0.33, noisy, seed=4)(x, 0.1, 0.0) for x in range(5)]
    b = [ScriptedDemonstrator(safe, 0.33, noisy, seed=4)(x, 0.1, 0.0) for x in range(5)]
    assert a == b
    # about caution × the safe speed ahead (noise and drift: a few cm/s), steering back to y = 0
    assert all(abs(s - noisy.caution * 1.5) < 0.15 and y < 0 for s, y in a), a
    with pytest.raises(ValueError, match="caution"):
        DemonstratorConfig(caution=3.0)


def test_scripted_demonstrator_is_more_cautious_on_the_classes_it_is_told_of():
    safe = lambda x: 1.0  # noqa: E731
    terrain = lambda x: "gravel" if x >= 5 else "asphalt"  # noqa: E731
    quiet = DemonstratorConfig(
        caution=0.8,
        caution_by_class=(("gravel", 0.6),),
        noise_mps=0.0,
        drift_mps=0.0,
        over_caution_rate_hz=0.0,
        reaction_delay_s=0.0,
    )
    demo = ScriptedDemonstrator(safe, dt_s=0.33, config=quiet, look_ahead_m=1.0, seed=0, class_at=terrain)
    speeds = [demo(x, 0.0, 0.0)[0] for x in (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)]
    assert speeds[:3] == pytest.approx([0.8, 0.8, 0.8])  # asphalt ahead: the default caution
    assert speeds[-1] == pytest.approx(0.6)  # gravel ahead (x + 1 m ≥ 5), reached at the stick's rate
    blind = ScriptedDemonstrator(safe, dt_s=0.33, config=quiet, look_ahead_m=1.0, seed=0)
    assert blind(6.0, 0.0, 0.0)[0] == pytest.approx(0.8)  # told no class: caution everywhere
    with pytest.raises(ValueError, match="gravel"):
        DemonstratorConfig(caution_by_class=(("gravel", 0.0),))


def test_teleop_keys_change_the_command_within_limits():
    c = TeleopCommand(speed_mps=1.9)
    c.on_key(KEY_UP)
    c.on_key(KEY_UP)
    assert c.speed_mps == 2.0
    c.on_key(KEY_DOWN)
    c.on_key(KEY_LEFT)
    assert c.speed_mps == pytest.approx(1.9) and c.yaw_rate_rps == pytest.approx(0.1)
    c.on_key(KEY_SPACE)
    assert (c.speed_mps, c.yaw_rate_rps, c.done) == (0.5, 0.0, False)
    c.on_key(KEY_Q)
    assert c.done
    c.on_stick(1.0, 0.5)
    assert c.speed_mps == 2.0 and c.yaw_rate_rps == pytest.approx(-0.5)


def test_teleop_help_lists_every_key_and_the_current_command():
    c = TeleopCommand()
    c.on_key(KEY_UP)
    c.on_key(KEY_LEFT)
    keys, effects = (column.splitlines() for column in c.help_text())
    assert keys == ["Up / Down", "Left / Right", "Space", "Q / Esc", "speed", "yaw rate"]
    assert effects[-2:] == ["0.90 m/s", "+0.10 rad/s"]
    assert len(effects) == len(keys)


def test_collect_records_the_env_with_labels_and_resumes(tmp_path, capsys):
    out = tmp_path / "demos"
    args = [
        "collect",
        "--trails",
        "grass",
        "--frames",
        "4",
        "--out",
        str(out),
        "--image-size",
        "96x64",
        "--no-progress",
        "--chunk-frames",
        "3",
    ]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["recorded"] == 4
    assert main([*args[:4], "6", *args[5:]]) == 0  # resume to 6 frames: 2 more
    assert json.loads(capsys.readouterr().out)["recorded"] == 2
    data = DemoDataset(out).load(images=True)
    assert data["image"].shape == (6, 64, 96, 3) and data["image"].std() > 5
    assert {3, 7} & set(np.unique(data["labels"]).tolist())  # grass or sky pixels were labelled
    assert np.all(data["speed_cmd_mps"] >= 0.5) and set(data["trail"]) == {"course_grass"}
    assert main(["data", "info", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 6
    assert main(["data", "info", str(out)]) == 0
    assert "speed histogram" in capsys.readouterr().out
    assert main(["data", "show", str(out), "--out", str(tmp_path / "sheet.png"), "--count", "4"]) == 0
    assert (tmp_path / "sheet.png").stat().st_size > 1000 and (tmp_path / "sheet.svg").exists()


def test_collect_rejects_unknown_trails_and_teleop_without_display(tmp_path, capsys, monkeypatch):
    assert main(["collect", "--trails", "no_such_trail", "--frames", "2", "--out", str(tmp_path / "x")]) == 2
    assert "no_such_trail" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["teleop", "--out", str(tmp_path / "t")]) == 2
    assert "needs a display" in capsys.readouterr().err
