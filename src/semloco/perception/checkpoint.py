"""Checkpoint files: a torch-saved dict with a ``kind``, a version and what rebuilds the model.

Kinds: ``segmentation`` (an `FCHarDNet` pre-trained for RUGD classes) and ``speed-policy`` (a
speed head and, by embedding kind, what feeds it). Loading names the file and the problem when
it is missing, unreadable, of another kind or of an unknown version.

A checkpoint holds plain data only: tensors, numbers, strings, None, and lists, tuples and dicts
of them. It is loaded with ``torch.load(..., weights_only=True)``, which unpickles nothing
else, so a shared checkpoint crafted to run code on load is refused before any of it runs
(`CheckpointError`, naming `convert_checkpoint`); `save_checkpoint` refuses a payload that
could not be loaded back that way. A file written by an older tool that pickled other objects
(numpy arrays, dataclasses) can be converted once, by someone who trusts it:
``semloco checkpoint convert OLD NEW --trust``.
"""

from __future__ import annotations

import dataclasses
import enum
import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import torch

CHECKPOINT_VERSION = 1
KINDS = ("segmentation", "speed-policy")


class CheckpointError(ValueError):
    """A checkpoint that cannot be used here (missing, corrupt, another kind or version)."""


_PLAIN = (bool, int, float, str, type(None), torch.Tensor, torch.Size, torch.dtype, torch.device)


def check_plain(value: Any, where: str = "payload") -> None:
    """Raise `ValueError` naming the first entry of ``value`` that ``weights_only`` loading
    would refuse (anything but tensors, numbers, strings, None and lists, tuples and dicts of
    them with string or number keys)."""
    if isinstance(value, _PLAIN):
        return
    if isinstance(value, dict):
        for key, item in value.items():
            if not isinstance(key, str | int | float | bool):
                raise ValueError(f"{where}: key {key!r} is a {type(key).__name__}, not a plain value")
            check_plain(item, f"{where}[{key!r}]")
        return
    if isinstance(value, list | tuple):
        for i, item in enumerate(value):
            check_plain(item, f"{where}[{i}]")
        return
    raise ValueError(
        f"{where} is a {type(value).__module__}.{type(value).__qualname__}: a checkpoint holds "
        "tensors, numbers, strings and lists/tuples/dicts of them only (convert it to one of those)"
    )


def save_checkpoint(path: Path | str, kind: str, payload: dict) -> Path:
    """Write atomically (temporary file + rename): a crash never leaves half a checkpoint.

    Raises
    ------
    ValueError
        For an unknown kind, or a payload holding anything but plain data (`check_plain`).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    check_plain(payload)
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
        data = torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as err:  # weights_only refused something before running it
        raise CheckpointError(
            f"{path}: needs pickle to load (it holds objects beyond tensors and plain data), and a "
            "checkpoint is loaded as tensors and data only, so that a crafted file cannot run code. "
            f"If you trust where it came from, convert it once: semloco checkpoint convert {path} NEW "
            f"--trust ({err})"
        ) from err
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


def _to_plain(value: Any) -> Any:
    """``value`` with numpy arrays and scalars as tensors and numbers, dataclasses and enums as
    their fields and values, sets as sorted lists (what an older tool may have pickled)."""
    if isinstance(value, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(value))
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, enum.Enum):
        return _to_plain(value.value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, dict):
        return {k: _to_plain(v) for k, v in value.items()}
    if isinstance(value, set | frozenset):
        return sorted(_to_plain(v) for v in value)
    if isinstance(value, list | tuple):
        return type(value)(_to_plain(v) for v in value)
    return value


def convert_checkpoint(old: Path | str, new: Path | str, trust: bool = False) -> Path:
    """Rewrite a checkpoint that needs pickle (an older tool's) as plain data, loadable safely.

    Loading ``old`` runs whatever code it was made to run: only with ``trust=True``, for a
    file whose origin you trust. The result has the same entries, with numpy values as tensors
    and numbers and dataclasses as dicts (`check_plain` holds for it).

    Raises
    ------
    CheckpointError
        Without ``trust``, or for a file that is no semloco checkpoint.
    ValueError
        When an entry has no plain form.
    """
    old, new = Path(old), Path(new)
    if not trust:
        raise CheckpointError(
            f"{old}: converting unpickles the file, which can run code it carries; pass trust=True "
            "(--trust) only for a file whose origin you trust"
        )
    if not old.is_file():
        raise CheckpointError(f"{old}: no such checkpoint file")
    data = torch.load(old, map_location="cpu", weights_only=False)
    kind = data.get("kind") if isinstance(data, dict) else None
    if kind not in KINDS:
        raise CheckpointError(f"{old}: not a semloco checkpoint (kind {kind!r}; known: {KINDS})")
    payload = {k: _to_plain(v) for k, v in data.items() if k not in ("kind", "version")}
    return save_checkpoint(new, kind, payload)
