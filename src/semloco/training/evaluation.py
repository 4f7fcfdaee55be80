"""How well a speed policy matches the demonstrator on a demonstration folder (no env walked)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from semloco.control.gait import SPEED_CLIP_MPS
from semloco.demos.dataset import DemoDataset
from semloco.perception.policy import SpeedPolicy


def r_squared(predicted: np.ndarray, reference: np.ndarray) -> float:
    """Coefficient of determination of ``predicted`` against ``reference`` (NaN if constant)."""
    ss_tot = float(np.sum((reference - reference.mean()) ** 2))
    return 1.0 - float(np.sum((predicted - reference) ** 2)) / ss_tot if ss_tot > 0 else float("nan")


def segment_r2(policy: SpeedPolicy, demos: Path | str, progress: bool = False) -> dict:
    """Per-segment mean speed of the policy vs the demonstrator on a demonstration folder.

    Frames are grouped by (walk, trail segment under the look-ahead point); R² of the policy's
    per-segment mean command against the demonstrator's, plus the per-segment table, and
    ``frame_mse``: the mean squared error of the policy's speed against the demonstrator's
    command over every frame (the training's validation MSE, on this folder).
    """
    from tqdm import tqdm

    ds = DemoDataset(demos)
    rows: dict[tuple, list] = {}
    squared, frames = 0.0, 0
    for chunk in tqdm(list(ds.chunks(images=True)), desc="evaluate", disable=not progress):
        pred = policy.predict(chunk.arrays["image"])
        squared += float(np.sum((np.asarray(pred, float) - chunk.arrays["speed_cmd_mps"]) ** 2))
        frames += len(chunk)
        names = chunk.terrain_names("terrain_ahead")
        for k in range(len(chunk)):
            key = (chunk.meta.get("walk_id", -1), int(chunk.arrays["segment"][k]))
            r = rows.setdefault(key, [names[k], [], []])
            r[1].append(float(chunk.arrays["speed_cmd_mps"][k]))
            r[2].append(float(pred[k]))
    demo = np.array([np.mean(np.clip(r[1], *SPEED_CLIP_MPS)) for r in rows.values()])
    pol = np.array([np.mean(r[2]) for r in rows.values()])
    r2 = r_squared(pol, demo)
    return {
        "r2": round(r2, 4),
        "frame_mse": round(squared / max(frames, 1), 6),
        "segments": [
            {
                "walk": int(k[0]),
                "segment": k[1],
                "terrain": r[0],
                "frames": len(r[1]),
                "demonstrator_mps": round(float(d), 4),
                "policy_mps": round(float(p), 4),
            }
            for (k, r), d, p in zip(rows.items(), demo, pol, strict=True)
        ],
    }
