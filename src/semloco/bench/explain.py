"""``semloco bench explain RUN_DIR``: why every stored failure happened, one figure each.

Every benchmark stores its runs' failure records beside them (``runs/<slug>.failures.npz``,
`semloco.bench.runner.FAILURE_RECORDS_SUFFIX`; `semloco.sim.forensics`). `explain_run_dir`
finds every such file under a folder, rebuilds each record's world and replays it
(`semloco.bench.replay`), runs the rule set (`semloco.bench.fall_rules`) and writes, into
``OUT`` (default ``RUN_DIR/explain``):

- per failure, ``<slug>-<k>.png`` and ``.svg``: its timeline with the triggered rules marked
  (`semloco.bench.figures.forensics.failure_timeline_figure`), and with ``video`` an MP4 of
  its last seconds from the chase camera (``<slug>-<k>.mp4``; needs the ``video`` extra);
- ``explain.json``: per failure its run, kind, terrain, place (inside a class, or at a
  boundary where the feet stood on two classes in the last `CAUSE_WINDOW_S`), root cause and
  every triggered rule with its onset; and the counts of causes by terrain class;
- ``explain.md``: the same as tables.

``viewer`` plays each record in MuJoCo's interactive viewer instead of writing video (needs
a display).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from semloco.bench.fall_rules import CAUSE_WINDOW_S, RULES, UNEXPLAINED, Timeline, diagnose
from semloco.bench.report import markdown_table, stamped
from semloco.bench.runner import FAILURE_RECORDS_SUFFIX
from semloco.sim.forensics import FailureRecord, load_records

VIDEO_FPS = 50.0
"""Frames a second of the replayed videos (every eighth tick)."""


@dataclass(frozen=True)
class ExplainedFailure:
    """One failure explained: where it came from, what it was, why, and its files."""

    source: str
    index: int
    kind: str
    reason: str
    terrain: str | None
    place: str
    t_s: float
    x_m: float
    cause: str
    hits: tuple[dict, ...]
    standing: tuple[str, ...]
    figure: str
    video: str | None = None
    world_changed: bool = False
    viewer_frames: int | None = None

    def to_json(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class ExplainReport:
    """Every failure explained, and the counts of causes by terrain class."""

    run_dir: str
    failures: tuple[ExplainedFailure, ...]
    counts: dict[str, dict[str, int]] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "run_dir": self.run_dir,
            "rules": [{"rule": r.name, "summary": r.summary} for r in RULES],
            "cause_window_s": CAUSE_WINDOW_S,
            "failures": [f.to_json() for f in self.failures],
            "counts": self.counts,
        }


def record_files(run_dir: Path | str) -> list[Path]:
    """Every failure-record file under ``run_dir`` (a benchmark's output folder), sorted."""
    root = Path(run_dir)
    if root.is_file():
        return [root]
    return sorted(root.rglob(f"*{FAILURE_RECORDS_SUFFIX}"))


def place_of(tl: Timeline) -> str:
    """``"inside CLASS"``, or ``"boundary A|B"`` where the feet stood on several classes in
    the last `CAUSE_WINDOW_S` before the failure."""
    if tl.foot_terrain is None or not tl.terrain_names:
        return f"inside {tl.terrain}"
    recent = tl.t_s >= tl.failure_t_s - CAUSE_WINDOW_S
    names = sorted({tl.terrain_names[i] for i in np.unique(tl.foot_terrain[recent])})
    return f"boundary {'|'.join(names)}" if len(names) > 1 else f"inside {names[0] if names else tl.terrain}"


def explain_run_dir(
    run_dir: Path | str,
    out: Path | str | None = None,
    video: bool = False,
    viewer: bool = False,
    progress: Callable[[ExplainedFailure], None] | None = None,
) -> ExplainReport:
    """Explain every stored failure record under ``run_dir`` (see the module docstring).

    Raises
    ------
    ValueError
        ``run_dir`` holds no failure record, or ``video`` without the video extra, or
        ``viewer`` without a display.
    """
    run_dir = Path(run_dir)
    files = record_files(run_dir)
    if not files:
        raise ValueError(
            f"no failure records ({FAILURE_RECORDS_SUFFIX}) under {run_dir}: runs stored before the "
            "forensics existed have none (walk them again), and a run without failures has none"
        )
    if video:
        from semloco.video import ffmpeg_exe

        ffmpeg_exe()  # VideoUnavailableError (a ValueError) names the extra
    if viewer:
        _check_display()
    out = Path(out) if out is not None else (run_dir if run_dir.is_dir() else run_dir.parent) / "explain"
    out.mkdir(parents=True, exist_ok=True)
    explained: list[ExplainedFailure] = []
    replays: dict[str, Any] = {}
    try:
        for path in files:
            stem = (
                path.name[: -len(FAILURE_RECORDS_SUFFIX)]
                if path.name.endswith(FAILURE_RECORDS_SUFFIX)
                else path.stem
            )
            for k, record in enumerate(load_records(path)):
                replay = _replay_for(replays, record, camera=video)
                item = _explain_one(replay, record, out, f"{stem}-{k}", _relative(path, run_dir), k, video)
                if viewer:
                    from dataclasses import replace

                    from semloco.bench.replay import play_in_viewer

                    item = replace(item, viewer_frames=play_in_viewer(replay, record, loops=1))
                explained.append(item)
                if progress:
                    progress(item)
    finally:
        for replay in replays.values():
            replay.close()
    report = ExplainReport(str(run_dir), tuple(explained), cause_counts(explained))
    (out / "explain.json").write_text(json.dumps(stamped(report.to_json()), indent=2))
    (out / "explain.md").write_text(format_explain(report))
    return report


def _explain_one(replay, record: FailureRecord, out: Path, name: str, source: str, k: int, video: bool):
    from semloco.bench.figures import save_figure
    from semloco.bench.figures.forensics import failure_timeline_figure

    tl = replay.timeline(record)
    diagnosis = diagnose(tl)
    png, _ = save_figure(failure_timeline_figure(tl, diagnosis), out / name)
    movie = None
    if video:
        movie = _write_video(replay, record, out / f"{name}.mp4")
    f = record.failure
    return ExplainedFailure(
        source=source, index=k, kind=f.kind, reason=f.reason, terrain=f.terrain, place=place_of(tl),
        t_s=float(tl.failure_t_s), x_m=float(f.x_m), cause=diagnosis.cause,
        hits=tuple(_hit_json(h, tl) for h in diagnosis.hits), standing=diagnosis.standing, figure=png.name,
        video=movie, world_changed=bool(tl.extra.get("world_changed", False)),
    )  # fmt: skip


def _hit_json(hit, tl: Timeline) -> dict:
    data = hit.to_json()
    data["before_failure_s"] = round(tl.failure_t_s - hit.t_s, 4)
    return data


def _replay_for(replays: dict, record: FailureRecord, camera: bool):
    """One `Replay` per world (records of a run share it)."""
    from semloco.bench.replay import Replay

    c = record.context
    world = (c.task, c.course, c.course_segments, c.terrain_seed, c.catalogue, c.world_config)
    key = json.dumps([*world, c.profile, c.model_path], sort_keys=True)
    if key not in replays:
        replays[key] = Replay(c, camera=camera)
    return replays[key]


def _write_video(replay, record: FailureRecord, path: Path) -> str:
    from semloco.video import Mp4Writer

    with Mp4Writer(path, fps=VIDEO_FPS) as writer:
        for frame in replay.frames(record, VIDEO_FPS):
            writer.write(frame)
    return path.name


def _check_display() -> None:
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ValueError("--viewer needs a display (DISPLAY is not set); the figures and --video need none")


def _relative(path: Path, root: Path) -> str:
    try:
        return str(path.relative_to(root))
    except ValueError:
        return str(path)


def cause_counts(items) -> dict[str, dict[str, int]]:
    """Root causes counted by terrain class of the failure: ``{cause: {terrain: n}}``, causes
    in the rule set's order (``unexplained`` last)."""
    order = [r.name for r in RULES] + [UNEXPLAINED]
    counts: dict[str, dict[str, int]] = {}
    for item in items:
        row = counts.setdefault(item.cause, {})
        terrain = item.terrain or "unknown"
        row[terrain] = row.get(terrain, 0) + 1
    return {c: dict(sorted(counts[c].items())) for c in order if c in counts}


def format_explain(report: ExplainReport) -> str:
    """The report's Markdown: one row per failure, then causes by terrain class."""
    rows = [
        [
            f"{f.source} #{f.index}", f.kind, f.place, f"{f.t_s:.2f}", f"{f.x_m:.2f}",
            f.cause.replace("_", " "),
            "; ".join(f"{h['rule']} {-h['before_failure_s']:+.2f} s" for h in f.hits) or "—",
            f"[figure]({f.figure})" + (f", [video]({f.video})" if f.video else ""),
        ]
        for f in report.failures
    ]  # fmt: skip
    terrains = sorted({t for row in report.counts.values() for t in row})
    counts = [
        [c.replace("_", " "), *(row.get(t, 0) for t in terrains), sum(row.values())]
        for c, row in report.counts.items()
    ]
    changed = [f for f in report.failures if f.world_changed]
    note = (
        f"\n{len(changed)} record(s) replayed on a world whose classes changed since (catalogue digest): "
        "their contacts are today's ground's.\n"
        if changed
        else ""
    )
    return (
        f"Failures under {report.run_dir}: {len(report.failures)}; root cause = the earliest rule "
        f"triggered within {CAUSE_WINDOW_S:g} s before the failure (`semloco.bench.fall_rules`).\n\n"
        + markdown_table(
            ["run", "kind", "place", "t (s)", "x (m)", "root cause", "rules (onset)", "files"], rows
        )
        + "\n\nRoot causes by terrain class:\n\n"
        + markdown_table(["cause", *terrains, "all"], counts)
        + "\n"
        + note
    )


def progress_line(item: ExplainedFailure) -> None:
    """One line on stderr per explained failure."""
    print(
        f"  {item.source} #{item.index}: {item.kind} on {item.terrain} -> {item.cause}",
        file=sys.stderr,
        flush=True,
    )
