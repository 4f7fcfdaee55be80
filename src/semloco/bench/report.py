"""The benchmarks' report files and tables: one writer, one Markdown table, one CSV text.

`write_report` writes a benchmark's report folder (``NAME.json`` and, where the benchmark has
them, ``NAME.csv``, ``NAME.md`` and its figure as PNG and SVG); `markdown_table` builds every Markdown
table the benchmarks print or write; `csv_text` every CSV table. Every JSON file a benchmark
writes names the version that wrote it (`stamped`: ``"semloco_version"``); readers ignore the
key, so files without it load as before.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterable, Sequence
from csv import writer as csv_writer
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure


VERSION_KEY = "semloco_version"


def stamped(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with ``"semloco_version"`` (`semloco.__version__`, the version writing it) first."""
    from semloco import __version__

    return {VERSION_KEY: __version__, **{k: v for k, v in data.items() if k != VERSION_KEY}}


def read_report_json(path: Path | str, file_name: str, what: str) -> tuple[Path, Any]:
    """A stored report's JSON: ``path`` itself, or ``path/file_name`` for a folder; returns the
    file and its data. `ValueError` naming ``what`` (``"trail report"``) when it cannot be read."""
    path = Path(path)
    file = path / file_name if path.is_dir() else path
    try:
        return file, json.loads(file.read_text())
    except (OSError, ValueError) as err:
        raise ValueError(f"{path}: no readable {what} ({err})") from None


def write_json(path: Path | str, data: dict[str, Any]) -> Path:
    """Write a benchmark's JSON file (`stamped`, indented by 2) at ``path``; returns it."""
    path = Path(path)
    path.write_text(json.dumps(stamped(data), indent=2))
    return path


def looks_note(looks: str | None) -> str:
    """``", under the held-out looks"`` for a report's heading; "" for the plain look (None)."""
    names = {"train": "the training looks", "heldout": "the held-out looks"}
    return "" if looks in (None, "plain") else f", under {names.get(looks, repr(looks))}"


def profile_note(profile: str | None) -> str:
    """``", robot profile 'a1'"`` for a report's heading; "" for reports stored before robot
    profiles existed (they walked the ideal robot), so their Markdown stays as it was."""
    return "" if profile is None else f", robot profile {profile!r}"


def steering_note(steering: str | None) -> str:
    """``", steered by the operator"`` for a report's heading (a sweep's ``"none"``: nobody
    steered); "" for reports stored before the steering was chosen, so their Markdown stays."""
    notes = {"operator": ", steered by the operator", "odometry": ", steered by the policies' odometry"}
    return "" if steering is None else notes.get(steering, ", with no one steering")


def looks_suffix(looks: str) -> str:
    """``"-heldout"`` in a stored run's file name for runs under a range of looks (``looks``:
    its name or its `semloco.envs.looks.looks_key`); "" for the plain look."""
    from semloco.envs.looks import looks_of_key

    name = looks_of_key(looks)
    return "" if name == "plain" else f"-{name}"


def profile_suffix(profile: str) -> str:
    """``"-ideal"`` in a stored run's file name for a non-default robot profile, so runs of
    two robots can share a folder; "" for the default one."""
    from semloco.robot.profiles import DEFAULT_PROFILE

    return "" if profile == DEFAULT_PROFILE else f"-{profile}"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown table, one line per row, without a trailing newline.

    Cells are written with ``str``; format numbers before. For example
    ``markdown_table(["a", "b"], [[1, "x"]])`` gives::

        | a | b |
        |---|---|
        | 1 | x |
    """
    lines = [_row(header), "|" + "---|" * len(header)]
    for row in rows:
        if len(row) != len(header):
            raise ValueError(f"a row of {len(row)} cells in a table of {len(header)} columns: {list(row)}")
        lines.append(_row(row))
    return "\n".join(lines)


def _row(cells: Sequence[Any]) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]], line_end: str = "\r\n") -> str:
    """CSV text (quoted where a cell needs it) with ``line_end`` after every line.

    ``line_end`` stays a parameter because the stored reports differ: ``trail.csv`` ends its
    lines with ``\\r\\n`` (the csv module's default), ``sweep.csv`` with ``\\n``.
    """
    buf = io.StringIO()
    writer = csv_writer(buf, lineterminator=line_end)
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def write_report(
    out: Path | str,
    name: str,
    data: dict[str, Any],
    *,
    csv: str | None = None,
    markdown: str | None = None,
    picture: Figure | np.ndarray | None = None,
    picture_name: str | None = None,
    settings: dict[str, Any] | None = None,
) -> list[Path]:
    """Write a report folder: ``out/NAME.json`` and the optional CSV, Markdown and figure files.

    Parameters
    ----------
    out : path
        The report folder (created if missing).
    name : str
        File stem: ``NAME.json``, ``NAME.csv``, ``NAME.md``.
    data : dict
        The report's JSON (a record's ``to_json()``), written with an indent of 2, the
        version that wrote it (`stamped`) and its ``"provenance"``
        (`semloco.bench.provenance.provenance`, with ``settings``).
    csv, markdown : str, optional
        The CSV and Markdown texts, written as they are.
    picture : matplotlib.figure.Figure or (H, W, 3) uint8 array, optional
        A figure is written as ``picture_name`` (default ``NAME.png``) and an SVG beside it
        (`semloco.bench.figures.save_figure`); an image array as that PNG only.
    settings : dict, optional
        The benchmark's settings that change its numbers, for the provenance.

    Returns
    -------
    list of Path
        The files written, in the order above.
    """
    from semloco.bench.provenance import provenance

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = {**data, "provenance": provenance(settings)}
    texts = {f"{name}.json": json.dumps(stamped(data), indent=2), f"{name}.csv": csv, f"{name}.md": markdown}
    written = []
    for file_name, text in texts.items():
        if text is not None:
            (out / file_name).write_text(text)
            written.append(out / file_name)
    if picture is not None:
        path = out / (picture_name or f"{name}.png")
        if isinstance(picture, np.ndarray):
            from semloco.imageio import write_png

            written.append(write_png(path, picture))
        else:
            from semloco.bench.figures import save_figure

            written.extend(save_figure(picture, path))
    return written
