"""Publication figures with matplotlib: each a function from a typed result to a `Figure`.

| figure | drawn from | written by |
|---|---|---|
| `sweep_success_figure` | `SweepReport`: success rate against speed per class | ``bench sweep --report`` |
| `trail_paths_figure` | `TrailReport`: one row per run | ``bench trail``, ``demo`` |
| `unseen_speeds_figure` | `UnseenReport`: mean speed per trail beside the paper's | ``bench unseen`` |
| `perf_tracking_figure` | ``bench perf`` JSON: speed tracking | ``bench perf --out`` |
| `perf_timing_figure` | ``bench perf`` JSON: tick time, real-time factor | ``bench perf --out`` |
| `speed_map_figure` | frames, one `SpeedMapColumn` per policy | ``speedmap``, ``demo`` |
| `demonstrations_figure` | demonstration frames and commands | ``data show``, ``demo`` |
| `training_curves_figure` | a training log (JSON lines) | ``train``, ``pretrain``, ``demo`` |
| `contact_sheet_figure` | camera frames per class and look | ``render --contact-sheet`` |

`save_figure` writes a figure as PNG and SVG side by side; `semloco.bench.redraw` redraws a
results folder from its stored JSON. The package draws stored results only: it imports no
benchmark runner, env or simulator (a contract in pyproject.toml), so redrawing never walks.
"""

from semloco.bench.figures.base import FIGURE_SUFFIXES, new_figure, save_figure, terrain_colors
from semloco.bench.figures.learning import (
    SpeedMapColumn,
    contact_sheet_figure,
    demonstrations_figure,
    speed_map_figure,
    training_curves_figure,
)
from semloco.bench.figures.walking import (
    FAILURE_MARKERS,
    perf_timing_figure,
    perf_tracking_figure,
    sweep_success_figure,
    trail_paths_figure,
    unseen_speeds_figure,
)

__all__ = [
    "FAILURE_MARKERS",
    "FIGURE_SUFFIXES",
    "SpeedMapColumn",
    "contact_sheet_figure",
    "demonstrations_figure",
    "new_figure",
    "perf_timing_figure",
    "perf_tracking_figure",
    "save_figure",
    "speed_map_figure",
    "sweep_success_figure",
    "terrain_colors",
    "trail_paths_figure",
    "training_curves_figure",
    "unseen_speeds_figure",
]
