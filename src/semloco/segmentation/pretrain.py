"""Deprecated home of segmentation pre-training: it moved to `semloco.training.pretrain_segmentation`.

Reading a name here (``PretrainConfig``, ``pretrain``, ``augment``, ``evaluate_miou``,
``load_segmentation``, ``load_recipe``, ``export_segmentation``) still works and warns
(`DeprecationWarning`).
"""

from __future__ import annotations

import warnings

_MOVED = (
    "PretrainConfig",
    "augment",
    "evaluate_miou",
    "export_segmentation",
    "load_recipe",
    "load_segmentation",
    "pretrain",
)


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from semloco.training import pretrain_segmentation

    warnings.warn(
        f"semloco.segmentation.pretrain.{name} is deprecated; "
        f"import it from semloco.training.pretrain_segmentation",
        DeprecationWarning,
        stacklevel=2,
    )
    return getattr(pretrain_segmentation, name)
