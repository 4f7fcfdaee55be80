import numpy as np
import pytest
import torch

from semloco.cli import main
from semloco.imageio import write_png
from semloco.perception.checkpoint import CheckpointError, load_checkpoint
from semloco.segmentation.offroad_sim import OffroadSimConfig, generate_offroad_dataset
from semloco.segmentation.rugd import RugdDataset, RugdFormatError, colors_to_ids
from semloco.terrain.rugd import RUGD_CLASSES, colorize_labels, rugd_palette
from semloco.training.pretrain_segmentation import (
    PretrainConfig,
    export_segmentation,
    load_segmentation,
    pretrain,
)


def _tiny_rugd(root, scenes=("trail", "trail-5", "creek")):
    (root / "RUGD_annotation-colormap.txt").parent.mkdir(parents=True, exist_ok=True)
    (root / "RUGD_annotation-colormap.txt").write_text(
        "".join(f"{i} {n} {r} {g} {b}\n" for i, (n, (r, g, b)) in enumerate(RUGD_CLASSES))
    )
    for s, scene in enumerate(scenes):
        for k in range(2):
            ids = np.zeros((20, 24), np.uint8)
            ids[:8] = 7  # sky
            ids[8:, :12] = 3 + s  # grass / tree / pole
            ids[8:, 12:] = 10  # asphalt
            name = f"{scene}_{k:05d}.png"
            write_png(root / "RUGD_frames-with-annotations" / scene / name, rugd_palette()[ids] // 2)
            write_png(root / "RUGD_annotations" / scene / name, colorize_labels(ids))
    return root


def test_rugd_loader_reads_the_real_layout_and_split(tmp_path):
    root = _tiny_rugd(tmp_path / "RUGD")
    train, val, test = (RugdDataset(root, s) for s in ("train", "val", "test"))
    assert (len(train), len(val), len(test)) == (2, 2, 2)
    image, ids = val[0]
    assert image.shape == (20, 24, 3) and ids.shape == (20, 24)
    assert ids[0, 0] == 7 and ids[-1, 0] == 4 and ids[-1, -1] == 10
    small_img, small_ids = RugdDataset(root, "all", scale=0.5)[0]
    assert small_img.shape == (10, 12, 3) and set(np.unique(small_ids)) <= {3, 4, 5, 7, 10}
    odd = colorize_labels(ids)
    odd[0, 0] = (1, 2, 3)  # a colour not in the map → void
    assert colors_to_ids(odd, rugd_palette())[0, 0] == 0


def test_rugd_loader_names_layout_problems(tmp_path):
    with pytest.raises(RugdFormatError, match="not a RUGD folder"):
        RugdDataset(tmp_path)
    root = _tiny_rugd(tmp_path / "R")
    (root / "RUGD_annotations" / "trail" / "trail_00001.png").unlink()
    with pytest.raises(RugdFormatError, match="no annotation"):
        RugdDataset(root, "train")
    cmap = root / "RUGD_annotation-colormap.txt"
    cmap.write_text(cmap.read_text().replace("3 grass 0 102 0", "3 grass 1 2 3"))
    with pytest.raises(RugdFormatError, match="grass"):
        RugdDataset(root, "val")


@pytest.fixture(scope="module")
def offroad(tmp_path_factory):
    out = tmp_path_factory.mktemp("offroad")
    cfg = OffroadSimConfig(
        scenes=5, views_per_scene=2, width=96, height=72, objects_per_scene=20, texture_px=32
    )
    report = generate_offroad_dataset(out, cfg, seed=0, progress=False)
    return out, report


def test_offroad_sim_renders_labelled_driving_views_in_rugd_layout(offroad):
    out, report = offroad
    assert report["frames_written"] == 10
    assert report["class_share"]["sky"] > 0.05 and len(report["class_share"]) >= 6
    ds = RugdDataset(out, "all")
    image, ids = ds[0]
    assert image.shape == (72, 96, 3) and image.std() > 10
    assert ids[0].tolist().count(7) > 0 and (ids[-1] != 7).all()  # sky on top, ground at the bottom
    assert len(RugdDataset(out, "val")) == 2  # scene sim-000-004


def test_pretrain_writes_a_resumable_checkpoint_with_miou(offroad, tmp_path):
    data, _ = offroad
    ck = tmp_path / "seg.pt"
    cfg = PretrainConfig(epochs=1, batch_size=4, crop_hw=(48, 48))
    r = pretrain(data, ck, cfg, device="cpu", progress=False)
    assert r["epochs"] == 1 and 0.0 <= r["miou"] <= 1.0 and "sky" in r["iou"]
    with pytest.raises(FileExistsError, match="--resume"):
        pretrain(data, ck, cfg, device="cpu", progress=False)
    r2 = pretrain(
        data,
        ck,
        PretrainConfig(epochs=2, batch_size=4, crop_hw=(48, 48)),
        device="cpu",
        progress=False,
        resume=True,
    )
    assert load_checkpoint(ck, "segmentation")["epoch"] == 2 and r2["epoch"] == 2
    with pytest.raises(CheckpointError, match="another recipe"):
        pretrain(
            data,
            ck,
            PretrainConfig(epochs=3, batch_size=2, crop_hw=(48, 48)),
            device="cpu",
            progress=False,
            resume=True,
        )
    small = export_segmentation(ck, tmp_path / "small.pt")
    assert small.stat().st_size < 0.6 * ck.stat().st_size
    model = load_segmentation(small)
    out = model(torch.zeros(1, 3, 32, 32))
    assert out.shape == (1, 25, 32, 32) and out.dtype == torch.float32


def test_pretrain_cli_and_its_bad_input(offroad, tmp_path, capsys):
    data, _ = offroad
    args = [
        "pretrain",
        "--data",
        str(data),
        "--out",
        str(tmp_path / "s.pt"),
        "--epochs",
        "1",
        "--batch-size",
        "4",
        "--device",
        "cpu",
        "--no-progress",
    ]
    assert main(args) == 0
    assert "miou" in capsys.readouterr().out
    assert main(["pretrain", "--data", str(tmp_path / "nothing"), "--out", str(tmp_path / "t.pt")]) == 2
    assert "not a RUGD folder" in capsys.readouterr().err
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "junk.pt", "segmentation")


@pytest.mark.parametrize("looks", ["plain", "train"])
def test_each_shipped_segmentation_checkpoint_is_small_and_carries_its_metrics(looks):
    from semloco.resources import default_segmentation_checkpoint

    path = default_segmentation_checkpoint(looks)
    assert path.stat().st_size <= 20 * 2**20
    ck = load_checkpoint(path, "segmentation")
    assert ck["metrics"]["miou"] > 0.3 and ck["config"]["batch_size"] == 10
    model = load_segmentation(path)
    with torch.no_grad():
        emb = model.embed(torch.zeros(1, 3, 240, 424))
    assert emb.shape == (1, 48, 60, 106) and emb.dtype == torch.float32


def test_the_default_segmentation_network_follows_the_demonstrations_looks():
    from semloco.resources import default_segmentation_checkpoint

    assert default_segmentation_checkpoint() == default_segmentation_checkpoint("plain")
    assert default_segmentation_checkpoint("train") != default_segmentation_checkpoint("plain")
    with pytest.raises(ValueError, match="held-out looks are for evaluation"):
        default_segmentation_checkpoint("heldout")


def test_offroad_sim_under_a_range_of_looks_keeps_each_scene_and_changes_its_light(offroad, tmp_path):
    from dataclasses import replace

    from semloco.segmentation.offroad_sim import offroad_looks

    plain_dir, _ = offroad
    cfg = OffroadSimConfig(
        scenes=1, views_per_scene=2, width=96, height=72, objects_per_scene=20, texture_px=32, looks="heldout"
    )
    held = tmp_path / "held"
    generate_offroad_dataset(held, cfg, seed=0, progress=False)
    plain_image, plain_ids = RugdDataset(plain_dir, "all")[0]
    image, ids = RugdDataset(held, "all")[0]
    np.testing.assert_array_equal(ids, plain_ids)  # the same scene, labelled the same
    assert np.abs(image.astype(int) - plain_image.astype(int)).mean() > 5
    assert offroad_looks(held) == "heldout" and offroad_looks(plain_dir) == "plain"
    with pytest.raises(ValueError, match="other settings"):
        generate_offroad_dataset(held, replace(cfg, looks="train"), seed=0, progress=False)
    with pytest.raises(ValueError, match="held-out looks"):
        pretrain(held, tmp_path / "s.pt", PretrainConfig(epochs=1), device="cpu", progress=False)


def test_bench_segmentation_scores_each_checkpoint_on_each_set_and_names_its_looks(offroad, tmp_path, capsys):
    import json

    from semloco.resources import default_segmentation_checkpoint

    data, _ = offroad
    out = tmp_path / "seg.json"
    assert main(["bench", "segmentation", "--rugd", str(data), "--split", "all", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    name = f"{data.name}:all"
    expected = {"name": name, "kind": "rugd", "path": str(data), "looks": "plain", "frames": 10}
    assert report["sets"] == [expected]
    score = report["scores"][str(default_segmentation_checkpoint())][name]
    assert 0.0 <= score["miou"] <= 1.0 and "sky" in score["iou"]
    assert name in capsys.readouterr().out
    assert main(["bench", "segmentation"]) == 2  # no scoring set
    assert "scoring set" in capsys.readouterr().err
