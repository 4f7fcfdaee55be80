"""Perception cost on this machine: speed-policy frame rate, and behaviour-cloning time/memory.

- ``policy_fps``: embedding + speed map + region mean for one 424×240 frame at a time (what the
  robot does at 3 Hz), median over ``frames`` calls after a warm-up.
- ``bc``: behaviour cloning of the ``hidden`` head with cached embeddings on a demonstration
  folder (``demos``; the cache is built first if missing and timed separately), run in a child
  process so its peak resident memory is measured on its own.
"""

from __future__ import annotations

import multiprocessing as mp
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


def policy_fps(segmentation: Path, frames: int = 30, size: tuple[int, int] = (424, 240)) -> dict:
    from semloco.perception.fchardnet import FCHarDNet
    from semloco.perception.policy import SpeedPolicy
    from semloco.perception.segload import load_backbone
    from semloco.perception.speed_head import SpeedHead

    backbone = load_backbone(segmentation) if segmentation else FCHarDNet()
    policy = SpeedPolicy(backbone, SpeedHead(), "hidden", size).eval()
    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, (size[1], size[0], 3)).astype(np.uint8)
    for _ in range(3):
        policy(image)
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        policy(image)
        times.append(time.perf_counter() - t)
    med = float(np.median(times))
    return {
        "image_size": list(size),
        "threads": torch.get_num_threads(),
        "frame_ms_median": round(1e3 * med, 2),
        "fps": round(1.0 / med, 1),
    }


def _bc_child(demos, segmentation, epochs, out, queue) -> None:
    from semloco.training.bc import TrainConfig, train_speed_policy

    r = train_speed_policy(
        demos, out, TrainConfig(epochs=epochs), segmentation=segmentation, device="cpu", progress=False
    )
    queue.put(r)


def bc_cost(demos: Path, segmentation: Path, epochs: int = 60) -> dict:
    from semloco.demos import DemoDataset
    from semloco.training.bc import TrainConfig, initial_policy
    from semloco.training.features import cache_region_features

    ds = DemoDataset(demos)
    t = time.perf_counter()
    pol = initial_policy(TrainConfig(), Path(segmentation), ds.image_size, torch.device("cpu"))
    cache_region_features(demos, pol, Path(segmentation), progress=False)
    cache_s = time.perf_counter() - t
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        p = ctx.Process(
            target=_bc_child, args=(str(demos), str(segmentation), epochs, str(Path(tmp) / "p.pt"), q)
        )
        p.start()
        result = q.get()
        p.join()
        train_s = time.perf_counter() - t
    kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return {
        "frames": len(ds),
        "epochs": epochs,
        "cache_build_s": round(cache_s, 1),
        "train_s_with_cached_embeddings": round(train_s, 1),
        "peak_rss_gb": round(kib / 2**20, 3),
        "final_train_mse": result["train_mse"],
    }


def run_perception_perf(
    segmentation: Path | None, demos: Path | None, epochs: int = 60, frames: int = 30
) -> dict:
    report = {"policy": policy_fps(segmentation, frames)}
    if demos is not None:
        print("behaviour cloning with cached embeddings …", file=sys.stderr, flush=True)
        report["bc"] = bc_cost(demos, segmentation, epochs)
    return report
