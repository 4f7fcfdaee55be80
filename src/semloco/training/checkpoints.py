"""Training checkpoints: the state written after every epoch, and reading it back to resume.

A run's checkpoint holds, beside the model, the optimiser and RNG state, the finished epoch,
the per-epoch history and the recipe, so an interrupted run continues where its last finished
epoch left off. A run resumes only with the recipe it was started with; the epoch count alone
may grow. The file format itself (kinds, version, atomic writes) is
`semloco.perception.checkpoint`'s.
"""

from __future__ import annotations

from pathlib import Path

import torch

from semloco.perception.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from semloco.perception.fchardnet import FCHarDNet
from semloco.perception.policy import SpeedPolicy
from semloco.terrain.rugd import NUM_RUGD_CLASSES


def recipe_without_epochs(config: dict) -> dict:
    """A recipe as resuming compares it: every field but ``epochs`` (a resumed run may grow)."""
    recipe = dict(config)
    recipe.pop("epochs", None)
    return recipe


def save_policy_epoch(
    policy: SpeedPolicy,
    out: Path,
    *,
    optimizer: torch.optim.Optimizer,
    rng: torch.Generator,
    epoch: int,
    history: list[dict],
    metrics: dict,
    meta: dict,
) -> Path:
    """Write the speed-policy checkpoint ``out`` after ``epoch`` (1-based) finished."""
    return policy.save(
        out,
        optimizer=optimizer.state_dict(),
        rng_state=rng.get_state(),
        epoch=epoch,
        history=history,
        metrics=metrics,
        **meta,
    )


def restore_policy_run(
    out: Path,
    policy: SpeedPolicy,
    optimizer: torch.optim.Optimizer,
    rng: torch.Generator,
    *,
    meta: dict,
    embedding: str,
    device: torch.device,
) -> tuple[int, list[dict]]:
    """Load the run saved in ``out`` into ``policy``, ``optimizer`` and ``rng``; return its
    finished epochs and history. Raises `CheckpointError` when ``out`` was trained with
    another recipe (``meta["config"]``) or embedding."""
    ck = load_checkpoint(out, "speed-policy", map_location=device)
    old = recipe_without_epochs(ck.get("config", {}))
    new = recipe_without_epochs(meta["config"])
    if old != new or ck.get("embedding") != embedding:
        raise CheckpointError(f"{out}: trained with another recipe {old}; cannot resume with {new}")
    policy.backbone.load_state_dict(ck["backbone"])
    policy.head.load_state_dict(ck["head"])
    optimizer.load_state_dict(ck["optimizer"])
    rng.set_state(ck["rng_state"])
    return ck["epoch"], ck["history"]


def save_segmentation_epoch(
    out: Path,
    model: FCHarDNet,
    *,
    optimizer: torch.optim.Optimizer,
    rng: torch.Generator,
    epoch: int,
    history: list[dict],
    config: dict,
    data: str,
    metrics: dict,
) -> Path:
    """Write the segmentation checkpoint ``out`` after ``epoch`` (1-based) finished."""
    return save_checkpoint(
        out,
        "segmentation",
        {
            "num_classes": NUM_RUGD_CLASSES,
            "state_dict": model.state_dict(),
            "optimizer": optimizer.state_dict(),
            "rng_state": rng.get_state(),
            "epoch": epoch,
            "history": history,
            "config": config,
            "data": data,
            "metrics": metrics,
        },
    )


def restore_segmentation_run(
    out: Path,
    model: FCHarDNet,
    optimizer: torch.optim.Optimizer,
    rng: torch.Generator,
    *,
    config: dict,
    device: torch.device,
) -> tuple[int, list[dict]]:
    """Load the run saved in ``out`` into ``model``, ``optimizer`` and ``rng``; return its
    finished epochs and history. Raises `CheckpointError` when ``out`` was trained with
    another recipe than ``config``."""
    ck = load_checkpoint(out, "segmentation", map_location=device)
    old, new = recipe_without_epochs(ck.get("config", {})), recipe_without_epochs(config)
    if old != new:
        raise CheckpointError(f"{out}: was trained with another recipe {old}; cannot resume with {new}")
    model.load_state_dict(ck["state_dict"])
    optimizer.load_state_dict(ck["optimizer"])
    rng.set_state(ck["rng_state"])
    return ck["epoch"], ck["history"]
