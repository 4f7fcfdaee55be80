import json

import numpy as np
import pytest
import torch

from semloco.cli import main
from semloco.demos import DemoWriter, Frame
from semloco.perception.checkpoint import CheckpointError, save_checkpoint
from semloco.perception.fchardnet import FCHarDNet
from semloco.perception.pictures import overlay_speed_map
from semloco.perception.policy import SpeedPolicy, region_mask_for
from semloco.perception.speed_head import trapezoid_mask
from semloco.training.bc import TrainConfig, train_speed_policy
from semloco.training.evaluation import segment_r2

W, H = 96, 64


def _demos(root, n: int, seed: int):
    """Frames whose ground is one of two looks, each with its own commanded speed."""
    rng = np.random.default_rng(seed)
    w = DemoWriter(root, (W, H), chunk_frames=16)
    w.begin({"trail": "synthetic", "walk_id": 0})
    for k in range(n):
        slow = k % 2 == 0
        img = np.empty((H, W, 3), np.uint8)
        img[: H // 2] = (150, 180, 230)  # sky
        base = np.array([120, 60, 40] if slow else [60, 140, 60])
        img[H // 2 :] = np.clip(base + rng.normal(0, 12, (H - H // 2, W, 3)), 0, 255)
        w.append(
            Frame(
                image=img,
                speed_cmd_mps=0.6 if slow else 1.4,
                yaw_cmd_rps=0.0,
                proprio=np.zeros(38, np.float32),
                time_s=k / 3,
                x_m=float(k),
                y_m=0.0,
                terrain="mud" if slow else "grass",
                terrain_ahead="mud" if slow else "grass",
                max_safe_speed_ahead_mps=1.0,
                segment=k % 2,
            )
        )
    w.close()
    return root


# on parallel workers (`make test`), the whole module on one worker: its tests share the
# fixtures' folder (demonstrations, their feature cache, checkpoints)
pytestmark = pytest.mark.xdist_group("bc")


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    d = tmp_path_factory.mktemp("bc")
    torch.manual_seed(0)
    net = FCHarDNet().train()
    with torch.no_grad():  # settle the batch-norm statistics, as pre-training would
        for _ in range(20):
            net(torch.randn(4, 3, H, W))
    seg = save_checkpoint(d / "seg.pt", "segmentation", {"num_classes": 25, "state_dict": net.state_dict()})
    return _demos(d / "train", 32, 0), _demos(d / "val", 12, 1), seg, d


def _two_epochs_then_resumed(setup, embedding: str, epochs: int) -> tuple[dict, dict, object]:
    """Train ``embedding`` for two epochs, then resume the run to ``epochs``: both results and
    the checkpoint."""
    train, val, seg, d = setup
    out = d / f"{embedding}.pt"
    first = train_speed_policy(
        train,
        out,
        TrainConfig(embedding=embedding, epochs=2, batch_size=4),
        val_demos=val,
        segmentation=seg,
        device="cpu",
        progress=False,
    )
    resumed = train_speed_policy(
        train,
        out,
        TrainConfig(embedding=embedding, epochs=epochs, batch_size=4),
        val_demos=val,
        segmentation=seg,
        device="cpu",
        resume=True,
        progress=False,
    )  # resumed from epoch 2
    return first, resumed, out


@pytest.fixture(scope="module")
def hidden_policy(setup):
    """The ``hidden`` head trained 2 epochs, then resumed to 40 (batches of 4): the trained
    policy of the tests that judge what the head learned."""
    return _two_epochs_then_resumed(setup, "hidden", 40)


@pytest.fixture(scope="module")
def one_epoch_policy(setup):
    """A speed policy after one epoch of the default recipe: for the tests that use a policy."""
    train, _, seg, d = setup
    ck = d / "one_epoch.pt"
    train_speed_policy(train, ck, TrainConfig(epochs=1), segmentation=seg, device="cpu", progress=False)
    return ck


# the epochs each embedding's run is resumed to: what the hidden head learned is judged (it needs
# 40); the class-label run is judged on its resume and its outputs only
RESUMED_EPOCHS = {"hidden": 40, "class-label": 4}


def test_region_mask_on_the_feature_grid_is_the_trapezoid():
    m = region_mask_for((240, 424), 0.0, (60, 106))
    assert abs(int(m.sum()) - int(trapezoid_mask(60, 106).sum())) <= 0.1 * m.sum()
    cropped = region_mask_for((240, 424), 0.5, (15, 53))
    assert cropped.any() and not cropped[: 15 // 2].any()  # the region is in the bottom quarter


@pytest.mark.parametrize("embedding", ["hidden", "class-label"])
def test_frozen_embeddings_train_the_head_on_cached_region_features(setup, embedding, request):
    train, val, _, _ = setup
    if embedding == "hidden":
        first, r, out = request.getfixturevalue("hidden_policy")
    else:
        first, r, out = _two_epochs_then_resumed(setup, embedding, RESUMED_EPOCHS[embedding])
    assert first["epoch"] == 2 and first["val_mse"] is not None
    assert list((train / "cache").glob("hidden-*.npz"))
    assert r["epoch"] == RESUMED_EPOCHS[embedding]  # resumed from epoch 2
    policy = SpeedPolicy.from_checkpoint(out)
    if embedding == "hidden":
        assert r["val_mse"] < 0.5 * 0.16  # the variance of the commands: the head learned the looks
        # and what it learned is the demonstrations' rule: slow on the brown ground, fast on the green
        slow, fast = _val_speeds(policy, val)
        assert fast.min() > slow.max() and fast.mean() - slow.mean() > 0.4, (slow, fast)
    image = np.asarray(_frame_of(val, 0))
    assert isinstance(policy(image), float)
    assert policy.speed_map(image).shape == (H // 4, W // 4)


def _val_speeds(policy, val) -> tuple[np.ndarray, np.ndarray]:
    """The policy's speeds on the validation frames of the slow look (0.6 m/s) and the fast one (1.4)."""
    from semloco.demos import DemoDataset

    images = DemoDataset(val).load(images=True)["image"]
    speeds = np.array([policy(np.asarray(img)) for img in images])
    return speeds[0::2], speeds[1::2]


def _frame_of(root, k):
    from semloco.demos import DemoDataset

    return DemoDataset(root).load(images=True)["image"][k]


def test_scratch_trains_the_whole_network_end_to_end(setup):
    train, val, _, d = setup
    cfg = TrainConfig(
        embedding="scratch", epochs=1, batch_size=8, scratch_input_scale=0.5, scratch_crop_top_frac=0.5
    )
    before = FCHarDNet()
    r = train_speed_policy(train, d / "scratch.pt", cfg, val_demos=val, device="cpu", progress=False)
    assert r["frames"] == 32
    policy = SpeedPolicy.from_checkpoint(d / "scratch.pt")
    assert policy.crop_top_frac == 0.5 and policy.input_scale == 0.5
    moved = [
        not torch.equal(a, b)
        for a, b in zip(policy.backbone.state_dict().values(), before.state_dict().values(), strict=True)
    ]
    assert any(moved)
    assert isinstance(policy(_frame_of(val, 1)), float)


def test_per_segment_r2_and_pictures(setup, hidden_policy):
    _, val, _, _ = setup
    *_, out = hidden_policy  # the default recipe's embedding, 40 epochs in batches of 4
    policy = SpeedPolicy.from_checkpoint(out)
    report = segment_r2(policy, val)
    assert report["r2"] > 0.8 and len(report["segments"]) == 2
    img = _frame_of(val, 0)
    pic = overlay_speed_map(img, policy.speed_map(img), policy(img))
    assert pic.shape == img.shape and not np.array_equal(pic, img)


def test_bad_input_is_reported_before_work(setup, tmp_path, capsys):
    train, val, seg, d = setup
    policy_ck = d / "hidden.pt"
    if not policy_ck.exists():
        train_speed_policy(
            train, policy_ck, TrainConfig(epochs=1), segmentation=seg, device="cpu", progress=False
        )
    policy = SpeedPolicy.from_checkpoint(policy_ck)
    with pytest.raises(ValueError, match=r"uint8 images of shape \(64, 96, 3\)"):
        policy(np.zeros((240, 424, 3), np.uint8))
    with pytest.raises(CheckpointError, match="'segmentation' checkpoint, expected 'speed-policy'"):
        SpeedPolicy.from_checkpoint(seg)
    DemoWriter(tmp_path / "empty", (W, H))
    assert main(["train", "--demos", str(tmp_path / "empty"), "--out", str(tmp_path / "p.pt")]) == 2
    assert "holds no frames" in capsys.readouterr().err
    assert (
        main(
            [
                "train",
                "--demos",
                str(train),
                "--segmentation",
                str(policy_ck),
                "--out",
                str(tmp_path / "p.pt"),
            ]
        )
        == 2
    )
    assert "expected 'segmentation'" in capsys.readouterr().err
    assert (
        main(
            [
                "train",
                "--demos",
                str(train),
                "--segmentation",
                str(seg),
                "--epochs",
                "2",
                "--out",
                str(tmp_path / "p.pt"),
                "--no-progress",
                "--device",
                "cpu",
                "--json",
            ]
        )
        == 0
    )
    assert main(["bench", "policy", "--policy", str(tmp_path / "p.pt"), "--demos", str(val), "--json"]) == 0
    evaluated = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "r2" in evaluated and evaluated["frame_mse"] >= 0
    assert (
        main(
            [
                "speedmap",
                "--policy",
                str(tmp_path / "p.pt"),
                "--demos",
                str(val),
                "--out",
                str(tmp_path / "maps.png"),
                "--count",
                "2",
                "--labels",
                "mine",
            ]
        )
        == 0
    )
    assert (tmp_path / "maps.png").exists() and (tmp_path / "maps.svg").exists()
    assert "frame (demonstrator's command), mine" in capsys.readouterr().out
    assert (tmp_path / "p_curves.png").exists()  # training curves beside the checkpoint


def test_policy_drives_the_env_from_its_camera(one_epoch_policy):
    from semloco.envs import make_terrain_env

    policy = SpeedPolicy.from_checkpoint(one_epoch_policy)
    env = make_terrain_env(trail="grass", image_size=(W, H))
    try:
        obs, _ = env.reset(seed=0)
        for _ in range(2):
            image = obs["image"]
            speed = policy(image)
            obs, _, terminated, _, info = env.step(np.array([speed, 0.0], np.float32))
            assert not terminated and image.any()  # the policy saw a rendered frame, not a black one
        assert info["distance_m"] > 0.1  # and its commands walked the robot forward
    finally:
        env.close()


def test_class_label_cache_matches_the_policy_features(setup):
    from semloco.training.bc import initial_policy
    from semloco.training.features import cache_region_features

    train, _, seg, _ = setup
    policy = initial_policy(TrainConfig(embedding="class-label"), seg, (W, H), torch.device("cpu"))
    cached, _ = cache_region_features(train, policy, seg, progress=False)
    image = torch.from_numpy(_frame_of(train, 3)[None])
    with torch.no_grad():
        f = policy.features(policy.prepare(image))
    direct = f[:, :, policy.region_mask(tuple(f.shape[2:]))].permute(0, 2, 1)[0].numpy()
    assert (cached[3].astype(np.float32).argmax(-1) == direct.argmax(-1)).mean() > 0.95


def test_closed_loop_walks_the_trail_with_the_policy(setup, one_epoch_policy, capsys):
    _, val, _, _ = setup
    ck = one_epoch_policy
    assert (
        main(
            [
                "bench",
                "policy",
                "--policy",
                str(ck),
                "--demos",
                str(val),
                "--closed-loop",
                "--trail",
                "grass",
                "--json",
            ]
        )
        == 0
    )
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["trail"] == "course_grass" and out["segments"] and out["time_s"] > 5


def test_ablation_bench_runs_every_embedding_and_resumes(setup, tmp_path, capsys):
    train, val, seg, _ = setup
    args = [
        "bench",
        "ablation",
        "--seeds",
        "2",
        "--json",
        "--demos",
        str(train),
        "--val-demos",
        str(val),
        "--segmentation",
        str(seg),
        "--work",
        str(tmp_path / "abl"),
        "--epochs",
        "2",
        "--scratch-epochs",
        "1",
        "--scratch-frames",
        "8",
        "--device",
        "cpu",
    ]
    assert main(args) == 0
    import json

    report = json.loads(capsys.readouterr().out)
    assert set(report["table"]) == {"hidden", "class-label", "scratch"} and len(report["runs"]) == 6
    for emb, row in report["table"].items():  # each row summarises its own two seeds' runs
        runs = [r for r in report["runs"] if r["embedding"] == emb]
        assert sorted(r["seed"] for r in runs) == [0, 1], runs
        mse = np.array([r["val_mse"] for r in runs])
        assert row["val_mse_mean"] == pytest.approx(mse.mean(), abs=1e-4)
        assert row["val_mse_std"] == pytest.approx(mse.std(ddof=1), abs=1e-4)
    assert all(r["epochs"] == 2 for r in report["runs"] if r["embedding"] != "scratch")
    assert (tmp_path / "abl" / "ablation.md").read_text().count("|") > 12
    stamp = (tmp_path / "abl" / "policies" / "scratch-seed1.pt").stat().st_mtime_ns
    assert main(args) == 0  # a finished bench resumes to the same table without retraining
    assert json.loads(capsys.readouterr().out)["table"] == report["table"]
    assert (tmp_path / "abl" / "policies" / "scratch-seed1.pt").stat().st_mtime_ns == stamp
    assert main([*args[:2], "--seeds", "1", "--embeddings", "pixels", *args[4:]]) == 2
    assert "unknown embeddings" in capsys.readouterr().err


def test_video_of_the_learned_policy_walking(one_epoch_policy, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from semloco.demo import record_video

    path = record_video(one_epoch_policy, "grass", tmp_path / "walk.mp4", max_steps=3)
    data = path.read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000  # an MP4 container with frames in it
