"""``semloco demo``: the whole pipeline at laptop size, on the shipped defaults.

1. record a short scripted demonstration on the training trails (`DEFAULT`: 300 frames, about
   100 s of walking), and a validation one (150 frames) on another trail, the two in parallel
   processes;
2. behaviour-clone the speed policy on the shipped pre-trained FCHarDNet-70 (``hidden``,
   30 epochs);
3. walk a short mixed trail (``mixed_short``, 30 m) with Fixed-Slow, Fixed-Fast and the learned
   policy, on two worker processes (the runs are the same whatever the worker count);
4. write a report folder: the table (Markdown/JSON/CSV); figures (PNG and SVG) of the paths,
   the training curves, speed maps over camera frames and demonstration frames; and an MP4 of
   the learned policy walking the trail's first 40 s (chase view | camera view with the speed
   map).

Every stage reuses what an earlier, interrupted run left in the folder.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from semloco.bench.report import write_json

DEFAULT = {"frames": 300, "val_frames": 150, "trail": "mixed_short", "epochs": 30, "video_steps": 120}
"""``semloco demo``'s sizes: a few minutes on two cores. 300 + 150 demonstration frames (the
training walk sees every class of ``mixed_train_a`` up to its mulch), 30 epochs (the
validation MSE has levelled off by then), whole walks of the 30 m trail, a video of its first
120 skill periods (40 s). Issue 31 halved them from 600 + 300 frames, 60 epochs and a video
of the whole learned walk, for a demo within five minutes of a fresh clone."""

WALK_WORKERS = 2
"""Processes the trail walks and the two recordings run on (the results do not depend on it)."""

QUICK = {"frames": 30, "val_frames": 15, "trail": "grass", "epochs": 2, "walk_s": 5.0, "video_steps": 3}
"""``semloco demo --quick``: every stage at smoke size (a minute or two on two cores): 30 + 15
demonstration frames, two epochs, 5 s walks of the 12 m grass course, a 3-step video. The
numbers mean nothing; the run shows that every part installed and runs."""


def _say(msg: str) -> None:
    print(f"[demo] {msg}", file=sys.stderr, flush=True)


def record_video(
    policy_ckpt: Path, trail: str, out: Path, seed: int = 0, max_steps: int | None = None
) -> Path | None:
    """The learned policy walking ``trail``: chase camera beside the front camera with its speed map.

    The trail instance is the evaluation range's ``seed`` (`semloco.terrain.seeds`), as in the
    trail benchmark: terrain the demonstrations never showed."""
    from semloco.envs import make_terrain_env
    from semloco.envs.wrappers import RecoverFromFailures
    from semloco.perception.pictures import draw_text, overlay_speed_map
    from semloco.perception.policy import SpeedPolicy
    from semloco.policies import LearnedSpeed
    from semloco.sensors import MujocoCamera
    from semloco.terrain.seeds import EVALUATION
    from semloco.video import Mp4Writer, VideoUnavailableError

    speed_policy = SpeedPolicy.from_checkpoint(policy_ckpt)
    policy = LearnedSpeed("learned", speed_policy)
    w, h = speed_policy.image_size
    world_seed = EVALUATION.seed(seed)
    base = make_terrain_env(trail=trail, action_mode="skill", terrain_seed=world_seed, image_size=(w, h))
    env = RecoverFromFailures(base)
    chase = MujocoCamera(
        base.world.model, base.robot.data, "chase", w, h, hfield_versions=base.world.hfield_versions
    )
    try:
        writer = Mp4Writer(out, fps=1.0 / base.timing.skill_dt_s)
    except VideoUnavailableError as err:
        _say(f"no video: {err}")
        return None
    try:
        with writer:
            obs, info = env.reset(seed=seed)
            done, k = False, 0
            while not done and (max_steps is None or k < max_steps):
                action = policy(obs, info)
                view = overlay_speed_map(obs["image"], speed_policy.speed_map(obs["image"]), float(action[0]))
                side = chase.read().rgb.copy()
                draw_text(side, f"{info['x_m']:.1f} m", 6, 6)
                writer.write(np.concatenate([side, view], axis=1))
                obs, _, terminated, truncated, info = env.step(action)
                done, k = terminated or truncated, k + 1
    finally:
        chase.close()
        env.close()
    return out


def _record_demonstrations(out: Path, frames: int, val_frames: int, seed: int, stages: dict) -> None:
    """Stage 1: training and validation demonstrations, and a figure of some of their frames."""
    from semloco.bench.figures import demonstrations_figure, save_figure
    from semloco.bench.procs import reproducible_pool
    from semloco.demos import DemoDataset
    from semloco.demos.collect import collect

    _say(f"1/4 recording {frames} + {val_frames} demonstration frames (scripted demonstrator) …")
    t = time.perf_counter()
    # whole walks, so that every class of the training trails is seen; the training and the
    # validation demonstrations in two processes at once (the validation one without a bar)
    with reproducible_pool(WALK_WORKERS) as pool:
        recordings = [
            pool.submit(collect, out / "demos_train", ["mixed_train_a", "mixed_train_b"], frames, seed=seed),
            pool.submit(collect, out / "demos_val", ["mixed_val"], val_frames, seed=seed + 1, progress=False),
        ]
        for recording in recordings:
            recording.result()
    stages["record_s"] = round(time.perf_counter() - t, 1)
    sheet = DemoDataset(out / "demos_train").sample(12)
    save_figure(demonstrations_figure(sheet["image"], sheet["speed_cmd_mps"]), out / "demonstrations")


def _train_policy(out: Path, epochs: int, seed: int, stages: dict) -> tuple[Path, dict, dict]:
    """Stage 2: behaviour-clone the speed policy; returns its checkpoint, training result and R².
    Writes the training curves and the speed maps over validation frames."""
    from semloco.bench.figures import SpeedMapColumn, save_figure, speed_map_figure
    from semloco.bench.redraw import write_training_curves
    from semloco.demos import DemoDataset
    from semloco.perception.policy import SpeedPolicy
    from semloco.resources import default_segmentation_checkpoint
    from semloco.training import TrainConfig, segment_r2, train_speed_policy

    _say("2/4 behaviour cloning the speed policy on the shipped FCHarDNet-70 …")
    t = time.perf_counter()
    ckpt = out / "speed_policy.pt"
    train = train_speed_policy(
        out / "demos_train",
        ckpt,
        TrainConfig(epochs=epochs, seed=seed),
        val_demos=out / "demos_val",
        segmentation=default_segmentation_checkpoint(),
        device="auto",
        resume=True,
        progress=True,
    )
    policy = SpeedPolicy.from_checkpoint(ckpt)
    r2 = segment_r2(policy, out / "demos_val")
    stages["train_s"] = round(time.perf_counter() - t, 1)
    write_training_curves(ckpt.with_suffix(".log.jsonl"), title="speed policy (behaviour cloning)")
    val = DemoDataset(out / "demos_val").sample(4)
    images = val["image"]
    learned = SpeedMapColumn(
        "learned",
        np.stack([policy.speed_map(img) for img in images]),
        np.array([policy(img) for img in images]),
        policy.crop_top_frac,
    )
    fig = speed_map_figure(images, [learned], commands_mps=val["speed_cmd_mps"])
    save_figure(fig, out / "speed_maps")
    return ckpt, train, r2


def _walk_trail(out: Path, ckpt: Path, trail: str, stages: dict, walk_s: float | None = None) -> dict:
    """Stage 3: Fixed-Slow, Fixed-Fast and the learned policy on ``trail`` (each walk stopped
    after ``walk_s`` when given); returns the trail report."""
    from semloco.bench.trail import progress_line, run_trail_bench

    _say(f"3/4 walking {trail} with fixed-slow, fixed-fast and the learned policy …")
    t = time.perf_counter()
    report = run_trail_bench(
        ["fixed-slow", "fixed-fast", f"learned:{ckpt}"], trail, 1, WALK_WORKERS, out / "trail",
        progress_line, max_episode_s=walk_s, inline=False,
    )  # fmt: skip
    stages["walk_s"] = round(time.perf_counter() - t, 1)
    return report


def _write_readme(out: Path, summary: dict, train: dict, r2: dict, table: str) -> None:
    """The report folder's ``README.md``: the headline numbers, the trail table, the file list."""
    (out / "README.md").write_text(
        "# semloco demo report\n\n"
        f"Demonstrations: {summary['demonstrations']['frames']} frames; speed policy validation MSE "
        f"{train['val_mse']:.4f} (m/s)², per-segment R² {r2['r2']:.3f} on the validation trail.\n\n"
        + table
        + "\nFiles: figures `demonstrations.png`, `speed_policy_curves.png` (training curves), "
        "`speed_maps.png`, `trail/trail_paths.png` (each with an SVG beside it), the video "
        "`learned_walk.mp4`, `summary.json`.\n"
    )


def run_demo(
    out: Path | str = "reports/demo",
    frames: int = DEFAULT["frames"],
    val_frames: int = DEFAULT["val_frames"],
    trail: str = DEFAULT["trail"],
    seed: int = 0,
    epochs: int = DEFAULT["epochs"],
    video: bool = True,
    walk_s: float | None = None,
    video_steps: int | None = DEFAULT["video_steps"],
) -> dict:
    """Run the demo pipeline into ``out``; returns the summary (also ``out/summary.json``).

    ``walk_s`` stops each walk after that long (None: at the trail's end) and ``video_steps``
    the video after that many skill periods (None: with the walk); `DEFAULT` holds the
    default sizes, `QUICK` the smallest run that still goes through every stage."""
    from semloco.bench.trail_report import format_trail
    from semloco.demos import dataset_info
    from semloco.terrain import load_trail

    load_trail(trail)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    stages = {}
    _record_demonstrations(out, frames, val_frames, seed, stages)
    ckpt, train, r2 = _train_policy(out, epochs, seed, stages)
    report = _walk_trail(out, ckpt, trail, stages, walk_s)
    mp4 = None
    if video:
        _say("4/4 recording the learned policy's walk (MP4) …")
        t = time.perf_counter()
        mp4 = record_video(ckpt, trail, out / "learned_walk.mp4", seed=seed, max_steps=video_steps)
        stages["video_s"] = round(time.perf_counter() - t, 1)
    summary = {
        "out": str(out),
        "demonstrations": dataset_info(out / "demos_train"),
        "training": train,
        "validation_segment_r2": r2["r2"],
        "trail": [row.to_json() for row in report.summary],
        "video": str(mp4) if mp4 else None,
        "stages_s": stages,
        "total_s": round(time.perf_counter() - t0, 1),
    }
    write_json(out / "summary.json", summary)
    table = format_trail(report)
    _write_readme(out, summary, train, r2, table)
    print(table)
    print(f"report: {out}/README.md  ({summary['total_s']} s)")
    return summary
