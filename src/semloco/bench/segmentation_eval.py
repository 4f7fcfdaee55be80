"""How well segmentation checkpoints label frames: mIoU and pixel accuracy on scoring sets.

A scoring set is either a RUGD-layout folder (real RUGD, or `semloco offroad-sim` drawn under
some range of looks) or a demonstration folder recorded with labels (the A1's front camera:
another domain than the driving views the network was pre-trained on). Each set's range of
looks is read from the folder (``offroad_sim.json`` / ``dataset.json``) and reported with it,
so a held-out score is never mistaken for a training one.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class ScoringSet:
    """Frames and their RUGD label ids, with where they came from."""

    name: str
    kind: str
    """``rugd`` (a RUGD-layout folder) or ``demos`` (a demonstration folder)."""
    path: str
    looks: str
    images: list[np.ndarray]
    labels: list[np.ndarray]


def rugd_set(root: Path | str, split: str = "val") -> ScoringSet:
    """The ``split`` of a RUGD-layout folder."""
    from semloco.segmentation.offroad_sim import offroad_looks
    from semloco.segmentation.rugd import RugdDataset

    images, labels = RugdDataset(root, split).load_all()
    return ScoringSet(f"{Path(root).name}:{split}", "rugd", str(root), offroad_looks(root), images, labels)


def demos_set(root: Path | str, frames: int = 400) -> ScoringSet:
    """Up to ``frames`` labelled frames spread evenly over a demonstration folder.

    Raises
    ------
    ValueError
        The folder was recorded without labels (``semloco collect --no-labels``).
    """
    from semloco.demos import DemoDataset
    from semloco.demos.collect import writer_looks
    from semloco.demos.dataset import chunk_paths

    root = Path(root)
    ds = DemoDataset(root)
    chunks = chunk_paths(root)
    unlabelled = [p.name for p in chunks if not ds.read_chunk(p, images=False).meta.get("has_labels")]
    if unlabelled:
        raise ValueError(f"{root} has chunks recorded without labels ({unlabelled[:3]}…): nothing to score")
    s = ds.sample(frames, keys=("image", "labels"))
    return ScoringSet(root.name, "demos", str(root), writer_looks(root), list(s["image"]), list(s["labels"]))


def score_segmentation(checkpoints: list[Path | str], sets: list[ScoringSet], device: str = "auto") -> dict:
    """mIoU, pixel accuracy and per-class IoU of every checkpoint on every set.

    Returns a JSON-ready report: ``sets`` (name, kind, path, looks, frames) and ``scores``
    (checkpoint path → set name → `semloco.training.pretrain_segmentation.evaluate_miou`'s
    result), plus each checkpoint's pre-training ``data`` and the looks it was drawn under.
    """
    from semloco.perception.checkpoint import load_checkpoint, resolve_device
    from semloco.training.pretrain_segmentation import evaluate_miou, load_segmentation

    if not checkpoints or not sets:
        raise ValueError("score_segmentation needs at least one checkpoint and one scoring set")
    dev = resolve_device(device)
    scores, trained_on = {}, {}
    for ck in checkpoints:
        meta = load_checkpoint(ck, "segmentation")
        trained_on[str(ck)] = {"data": meta.get("data"), "epochs": meta.get("epoch")}
        model = load_segmentation(ck).float().to(dev)
        scores[str(ck)] = {s.name: evaluate_miou(model, s.images, s.labels, dev) for s in sets}
    return {
        "sets": [
            {"name": s.name, "kind": s.kind, "path": s.path, "looks": s.looks, "frames": len(s.images)}
            for s in sets
        ],
        "checkpoints": trained_on,
        "scores": scores,
    }


def format_scores(report: dict) -> str:
    """A plain table: one row per checkpoint, mIoU (pixel accuracy) per set."""
    names = [s["name"] for s in report["sets"]]
    looks = {s["name"]: s["looks"].split(":")[0] for s in report["sets"]}
    lines = ["checkpoint  " + "  ".join(f"{n} [{looks[n]}]" for n in names)]
    for ck, by_set in report["scores"].items():
        cells = [f"{by_set[n]['miou']:.3f} ({by_set[n]['pixel_accuracy']:.3f})" for n in names]
        lines.append(f"{Path(ck).name}  " + "  ".join(cells))
    return "\n".join(lines)
