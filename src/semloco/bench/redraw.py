"""Figures from stored results, without walking: ``semloco report redraw DIR`` (``make results``).

Each stored report in a folder (and its sub-folders) gets its figures drawn beside it, as PNG
and SVG (`semloco.bench.figures.save_figure`):

| stored file | figure files beside it |
|---|---|
| ``trail.json`` (a `TrailReport`) | ``trail_paths`` (``NAME.json``: ``NAME_paths``) |
| ``NAME.json`` (a `SweepReport`) | ``NAME`` |
| ``NAME.json`` (a ``bench perf`` report) | ``NAME_tracking``, ``NAME_timing`` |
| ``NAME.json`` (an `UnseenReport`) | ``NAME`` |
| ``NAME.json`` (a `FieldReport`, ``bench field``) | ``NAME`` (the maps from ``envs/fields``) |
| ``NAME.log.jsonl`` (a training log) | ``NAME_curves`` |

Other JSON files are left alone, and stored runs (``runs/``, ``learned_runs/`` folders) are
not reports. A report is recognised by its keys, so a report stored by hand under any name
is redrawn too.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

_KINDS = {
    "trail": {"trail", "repeats", "summary", "runs"},
    "sweep": {"speeds_mps", "trials", "terrains", "runs"},
    "perf": {"tick_ms_median", "tick_ms_p99", "speeds"},
    "unseen": {"profile", "repeats", "rows", "wall_s"},
    "field": {"fields", "policies", "summary", "runs"},
}

LOG_SUFFIX = ".log.jsonl"


def report_kind(data: Any) -> str | None:
    """``"trail"``, ``"sweep"``, ``"perf"``, ``"unseen"`` or ``"field"`` for a stored report of
    that benchmark, else None."""
    if not isinstance(data, dict):
        return None
    return next((kind for kind, keys in _KINDS.items() if keys <= data.keys()), None)


def redraw_report(path: Path | str) -> list[Path]:
    """Draw the figures of the report stored at ``path`` beside it; [] for a JSON file that is
    no report (see the module)."""
    from semloco.bench.figures import save_figure
    from semloco.bench.results import SweepReport, TrailReport, UnseenReport

    path = Path(path)
    data = json.loads(path.read_text())
    kind = report_kind(data)
    if kind == "trail":
        from semloco.bench.trail_report import path_plot

        name = "trail_paths" if path.stem == "trail" else f"{path.stem}_paths"
        return list(save_figure(path_plot(TrailReport.from_json(data)), path.with_name(name)))
    if kind == "sweep":
        from semloco.bench.sweep_report import sweep_figure

        return list(save_figure(sweep_figure(SweepReport.from_json(data)), path.with_suffix("")))
    if kind == "perf":
        from semloco.bench.perf import write_perf_figures

        return write_perf_figures(data, path)
    if kind == "unseen":
        from semloco.bench.figures import unseen_speeds_figure
        from semloco.policies import display_name

        fig = unseen_speeds_figure(UnseenReport.from_json(data), label=display_name)
        return list(save_figure(fig, path.with_suffix("")))
    if kind == "field":
        from semloco.bench.field_results import FieldReport
        from semloco.bench.figures.fields import field_paths_figure
        from semloco.policies import display_name
        from semloco.terrain.field import load_field

        report = FieldReport.from_json(data)
        fields = {name: load_field(name) for name in report.fields}
        fig = field_paths_figure(report, fields, label=display_name)
        return list(save_figure(fig, path.with_suffix("")))
    return []


def write_training_curves(log: Path | str, title: str = "") -> list[Path]:
    """Training curves of the training log ``NAME.log.jsonl`` as ``NAME_curves.png``/``.svg``
    beside it (`semloco.bench.figures.training_curves_figure`)."""
    from semloco.bench.figures import save_figure, training_curves_figure
    from semloco.training.logs import read_metrics_log

    log = Path(log)
    if not log.name.endswith(LOG_SUFFIX):
        raise ValueError(f"a training log is named NAME{LOG_SUFFIX}, got {log.name}")
    stem = log.name[: -len(LOG_SUFFIX)]
    fig = training_curves_figure(read_metrics_log(log), title=title or stem)
    return list(save_figure(fig, log.with_name(f"{stem}_curves")))


def redraw_results(folder: Path | str) -> list[Path]:
    """Redraw every figure of a results folder from its stored files (see the module);
    returns the files written, in path order."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no results folder {folder}")
    written = []
    for path in sorted(folder.rglob("*")):
        if any(part.endswith("runs") for part in path.relative_to(folder).parts[:-1]):
            continue  # a benchmark's stored runs, not reports
        if path.name.endswith(LOG_SUFFIX):
            written += write_training_curves(path)
        elif path.suffix == ".json":
            written += redraw_report(path)
    return written
