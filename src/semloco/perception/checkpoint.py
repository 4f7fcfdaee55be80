"""Checkpoint files: a torch-saved dict with a ``kind``, a version and what rebuilds the model.

Kinds: ``segmentation`` (an `FCHarDNet` pre-trained for RUGD classes) and ``speed-policy`` (a
speed head and, by embedding kind, what feeds it). Loading names the file and the problem when
it is missing, unreadable, of another kind or of an unknown version.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

CHECKPOINT_VERSION = 1
KINDS = ("segmentation", "speed-policy")


class CheckpointError(ValueError):
    """A checkpoint that cannot be used here (missing, corrupt, another kind or version)."""


def save_checkpoint(path: Path | str, kind: str, payload: dict) -> Path:
    """Write atomically (temporary file + rename): a crash never leaves half a checkpoint."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    torch.save({"kind": kind, "version": CHECKPOINT_VERSION, **payload}, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(path: Path | str, kind: str, map_location: str | torch.device = "cpu") -> dict:
    """Load a checkpoint and check that it is a ``kind`` checkpoint of a known version."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        data = torch.load(path, map_location=map_location, weights_only=False)
    except Exception as err:  # torch raises many types for a bad file
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(err).__name__}: {err})") from err
    if not isinstance(data, dict) or "kind" not in data:
        raise CheckpointError(f"{path}: not a semloco checkpoint (no 'kind' entry)")
    if data["kind"] != kind:
        raise CheckpointError(f"{path}: is a {data['kind']!r} checkpoint, expected {kind!r}")
    if data.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint version {data.get('version')!r}, this semloco reads {CHECKPOINT_VERSION}"
        )
    return data


def resolve_device(device: str) -> torch.device:
    """``auto`` → CUDA when available, else CPU; ``cpu``/``cuda`` as asked (CUDA checked)."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device not in ("cpu", "cuda") and not device.startswith("cuda:"):
        raise ValueError(f"device must be auto, cpu or cuda, got {device!r}")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError("device 'cuda' asked for but torch sees no CUDA GPU (use --device auto or cpu)")
    return torch.device(device)
