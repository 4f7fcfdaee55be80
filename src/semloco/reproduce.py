"""``semloco reproduce``: the paper-size pipeline, every stage resumable, into one folder.

Stages (each skipped or continued when its output exists):

1. segmentation pre-training — ``train/pretrain_paper.toml`` on RUGD (``--rugd DIR``) or on the
   paper-sized simulated off-road dataset; exported to ``segmentation.pt``;
2. demonstrations — 7239 training frames on the training trails, 700 validation frames on
   ``mixed_val`` (scripted demonstrator);
3. the perception ablation — hidden / class-label / scratch × 5 seeds, 60 epochs each, the
   scratch network at full size (`semloco.bench.ablation`, ``paper_size``);
4. the test-trail benchmark — every skill policy of the paper on ``paper_test_trail``
   (`semloco.bench.trail`);
5. the per-terrain safety sweep — rock, gravel (pebbles), grass, asphalt × 0.5…1.5 m/s × 5
   trials, with the learned policy's mean speed (`semloco.bench.sweep`);
6. the unseen trails — the learned policy's mean speed on each (the paper's Table 3,
   `semloco.bench.unseen`).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

from semloco.bench.report import write_json

PAPER_POLICIES = (
    "fixed-slow",
    "fixed-mean",
    "fixed-medium",
    "fixed-fast",
    "speed-only",
    "gait-only",
    "learned",
    "demonstrator",
    "oracle",
)
SWEEP_TERRAINS = ("rock", "gravel", "grass", "asphalt")


def _say(msg: str) -> None:
    print(f"[reproduce] {msg}", file=sys.stderr, flush=True)


def _pretrain_segmentation(out: Path, rugd: Path | str | None, device: str, seg: Path) -> None:
    """Stage 1: pre-train on RUGD or the simulated dataset (paper recipe), export to ``seg``."""
    from semloco.resources import data_path
    from semloco.segmentation.offroad_sim import generate_offroad_dataset
    from semloco.training.pretrain_segmentation import export_segmentation, load_recipe, pretrain

    _say("1/6 segmentation pre-training (paper recipe)")
    sim, cfg = load_recipe(data_path("train") / "pretrain_paper.toml")
    sim = replace(sim, looks="plain")  # stage 2 records its demonstrations under the plain look
    data = Path(rugd) if rugd else out / "offroad_sim"
    if rugd is None:
        generate_offroad_dataset(data, sim, seed=cfg.seed)
    pretrain(data, out / "segmentation_full.pt", cfg, device=device, resume=True)
    export_segmentation(out / "segmentation_full.pt", seg)


def _ablation(out: Path, seeds: int, seg: Path, device: str, scratch_size: str) -> dict:
    """Stage 3: the perception ablation on the stage-2 demonstrations; returns its report."""
    from semloco.bench.ablation import run_ablation

    _say(f"3/6 perception ablation (scratch network at {scratch_size} size)")
    scratch = (
        {
            "scratch_epochs": 60,
            "scratch_frames": None,
            "scratch_input_scale": 1.0,
            "scratch_crop_top_frac": 0.0,
        }
        if scratch_size == "paper"
        else {}  # run_ablation's defaults are the CPU size
    )
    return run_ablation(
        seeds,
        out / "ablation",
        out / "demos_train",
        out / "demos_val",
        seg,
        epochs=60,
        device=device,
        **scratch,
    )


def _sweep(out: Path, ckpt: Path, workers: int) -> dict:
    """Stage 5: the per-terrain safety sweep with the learned policy's speeds; returns its report."""
    from semloco.bench.sweep import learned_speeds, run_sweep
    from semloco.bench.sweep_report import write_sweep_report

    _say("5/6 per-terrain safety sweep")
    sweep = run_sweep(
        list(SWEEP_TERRAINS), trials=5, workers=workers, run_dir=out / "sweep" / "runs", inline=False
    )
    learned = learned_speeds(
        str(ckpt), list(SWEEP_TERRAINS), 5, workers, run_dir=out / "sweep" / "learned_runs"
    )
    sweep = replace(sweep, learned=learned)  # reports are frozen
    write_sweep_report(sweep, out / "sweep")
    return sweep


def _unseen(out: Path, ckpt: Path, repeats: int, workers: int):
    """Stage 6: the learned policy on the unseen trails; returns its report."""
    from semloco.bench.unseen import run_unseen_bench

    _say("6/6 unseen trails")
    return run_unseen_bench([f"learned:{ckpt}"], repeats=repeats, workers=workers, out=out / "unseen")


def run_reproduce(
    out: Path | str = "runs/reproduce",
    rugd: Path | str | None = None,
    device: str = "auto",
    workers: int = 1,
    repeats: int = 3,
    seeds: int = 5,
    segmentation: Path | str | None = None,
    scratch_size: str = "paper",
) -> dict:
    """Run (or resume) the whole pipeline; returns the paths of every report.

    ``scratch_size="cpu"`` trains the ablation's from-scratch network at the CPU size of
    `semloco.bench.ablation` (15 epochs, 1200 frames, bottom half at half resolution) instead
    of the paper's (60 epochs on every full frame, about 60 h on a 2-core CPU).
    """
    from semloco.bench.trail import run_trail_bench
    from semloco.demos.collect import collect

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    seg = Path(segmentation) if segmentation else out / "segmentation.pt"
    if not seg.exists():
        _pretrain_segmentation(out, rugd, device, seg)
    _say("2/6 demonstrations")
    collect(out / "demos_train", ["mixed_train_a", "mixed_train_b"], 7239, seed=0)
    collect(out / "demos_val", ["mixed_val"], 700, seed=1)
    if scratch_size not in ("paper", "cpu"):
        raise ValueError(f"scratch_size must be 'paper' or 'cpu', got {scratch_size!r}")
    ablation = _ablation(out, seeds, seg, device, scratch_size)
    ckpt = out / "ablation" / "policies" / "hidden-seed0.pt"
    _say("4/6 test-trail benchmark")
    policies = [
        p if p not in ("speed-only", "gait-only", "learned") else f"{p}:{ckpt}" for p in PAPER_POLICIES
    ]
    trail = run_trail_bench(policies, "paper_test_trail", repeats, workers, out / "trail", inline=False)
    sweep = _sweep(out, ckpt, workers)
    unseen = _unseen(out, ckpt, repeats, workers)
    summary = {
        "ablation": ablation["table"],
        "trail": [row.to_json() for row in trail.summary],
        "sweep": {name: cell.to_json() for name, cell in sweep.terrains.items()},
        "unseen": [row.to_json() for row in unseen.rows],
        "reports": {k: str(out / k) for k in ("ablation", "trail", "sweep", "unseen")},
        "total_s": round(time.perf_counter() - t0, 1),
    }
    write_json(out / "summary.json", summary)
    return summary
