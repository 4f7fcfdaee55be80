"""Deprecated home of behaviour cloning; its names moved to `semloco.training` and `semloco.bench`.

=========================  =====================================
old name here              new home
=========================  =====================================
``TrainConfig``            `semloco.training.bc`
``train_speed_policy``     `semloco.training.bc` (keyword-only options)
``cache_region_features``  `semloco.training.features`
``r_squared``              `semloco.training.evaluation`
``segment_r2``             `semloco.training.evaluation`
``closed_loop_r2``         `semloco.bench.policy_eval`
=========================  =====================================

Reading a name here still works and warns (`DeprecationWarning`); ``train_speed_policy`` read
here keeps its old positional parameters.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from semloco.training.bc import TrainConfig


def _train_speed_policy_positional(
    demos: Path | str,
    out: Path | str,
    config: TrainConfig | None = None,
    val_demos: Path | str | None = None,
    segmentation: Path | str | None = None,
    device: str = "auto",
    resume: bool = False,
    progress: bool = True,
    cache_dir: Path | str | None = None,
    tensorboard_dir: Path | str | None = None,
) -> dict:
    """`semloco.training.bc.train_speed_policy` with the old positional parameters."""
    from semloco.training.bc import train_speed_policy

    return train_speed_policy(
        demos,
        out,
        config,
        val_demos=val_demos,
        segmentation=segmentation,
        device=device,
        resume=resume,
        progress=progress,
        cache_dir=cache_dir,
        tensorboard_dir=tensorboard_dir,
    )


def _closed_loop_r2_dict(*args, **kwargs) -> dict:
    """`semloco.bench.policy_eval.closed_loop_r2` returning the old plain dict."""
    from semloco.bench.policy_eval import closed_loop_r2

    return closed_loop_r2(*args, **kwargs).to_json()


def _moved(name: str):
    """The object ``name`` now stands for, and its new module."""
    if name == "train_speed_policy":
        return _train_speed_policy_positional, "semloco.training.bc"
    if name == "TrainConfig":
        from semloco.training.bc import TrainConfig

        return TrainConfig, "semloco.training.bc"
    if name == "cache_region_features":
        from semloco.training.features import cache_region_features

        return cache_region_features, "semloco.training.features"
    if name in ("r_squared", "segment_r2"):
        from semloco.training import evaluation

        return getattr(evaluation, name), "semloco.training.evaluation"
    if name == "closed_loop_r2":
        return _closed_loop_r2_dict, "semloco.bench.policy_eval"
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __getattr__(name: str):
    obj, home = _moved(name)
    warnings.warn(
        f"semloco.perception.bc.{name} is deprecated; import it from {home}",
        DeprecationWarning,
        stacklevel=2,
    )
    return obj
