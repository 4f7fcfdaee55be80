"""Deprecated: the learning commands moved to `semloco.cli.learning`.

Only the documented ``default_segmentation()`` is still served here; it is
`semloco.resources.default_segmentation_checkpoint` now.
"""

from __future__ import annotations

import warnings


def __getattr__(name: str):
    if name == "default_segmentation":
        warnings.warn(
            "semloco.cli_learn.default_segmentation is deprecated; use "
            "semloco.resources.default_segmentation_checkpoint",
            DeprecationWarning,
            stacklevel=2,
        )
        from semloco.resources import default_segmentation_checkpoint

        return default_segmentation_checkpoint
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
