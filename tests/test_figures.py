"""Figures (matplotlib) from typed results, their files, the redraw of a results folder, and image
files through Pillow."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from semloco.bench.figures import (
    SpeedMapColumn,
    demonstrations_figure,
    new_figure,
    perf_timing_figure,
    perf_tracking_figure,
    save_figure,
    speed_map_figure,
    training_curves_figure,
)
from semloco.bench.redraw import redraw_results, report_kind
from semloco.bench.results import (
    LearnedSpeedCell,
    SweepCell,
    SweepReport,
    TrailPath,
    TrailReport,
    TrailResult,
)
from semloco.bench.sweep_report import PAPER_MAX_SAFE_SPEED_MPS, sweep_figure
from semloco.bench.trail_report import format_trail, path_plot, summarize
from semloco.cli import main
from semloco.imageio import ImageReadError, read_image, write_png
from semloco.sim.failures import Failure
from semloco.terrain import load_catalogue, load_trail
from semloco.training.logs import MetricsLog, read_metrics_log

RESULTS = Path(__file__).parents[1] / "docs" / "results"


def legend_texts(fig: Figure) -> list[str]:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for legend in legends for t in legend.get_texts()]


def a_sweep(learned: bool) -> SweepReport:
    rates = {"asphalt": {"0.5": 1.0, "1.0": 1.0, "1.5": 0.6}, "rock": {"0.5": 1.0, "1.0": 0.2, "1.5": 0.0}}
    return SweepReport(
        speeds_mps=(0.5, 1.0, 1.5),
        trials=5,
        terrains={
            name: SweepCell(
                success_rate=r, failures=("fall",), max_safe_speed_mps=0.5, catalogue_max_safe_speed_mps=1.0
            )
            for name, r in rates.items()
        },
        runs=(),
        wall_s=1.0,
        learned={"asphalt": LearnedSpeedCell(mean_speed_mps=1.2, failures=0)} if learned else None,
    )


def a_run(policy: str, seed: int, failures: tuple[Failure, ...]) -> TrailResult:
    x = tuple(float(v) for v in np.linspace(0.0, 29.0, 50))
    return TrailResult(
        policy=policy,
        trail="mixed_short",
        seed=seed,
        trail_length_m=30.0,
        completed=True,
        traversal_time_s=40.0,
        failures=len(failures),
        failure_log=failures,
        mean_speed_mps=0.75,
        mean_command_mps=0.8,
        speed_by_terrain_mps={"asphalt": 0.8},
        energy_j=100.0,
        path=TrailPath(x_m=x, y_m=tuple(0.1 * np.sin(np.asarray(x)))),
        wall_s=1.0,
    )


def a_trail_report() -> TrailReport:
    runs = (
        a_run("fixed-slow", 0, (Failure("fall", "trunk tipped over", 8.0, t_s=10.0, terrain="grass"),)),
        a_run("learned:/somewhere/policy.pt", 1, (Failure("stuck", "no progress", 20.0, t_s=30.0),)),
    )
    return TrailReport(
        trail="mixed_short", repeats=1, workers=1, wall_s=2.0, summary=summarize(runs), runs=runs
    )


def a_perf_report() -> dict:
    speeds = [
        {
            "commanded_mps": v,
            "mean_speed_mps": 0.95 * v,
            "tracking_error_pct": -5.0,
            "estimated_speed_mps": 0.97 * v,
            "lateral_drift_m": 0.1,
            "falls": 0,
            "tick_ms_median": 0.8 + 0.1 * v,
            "tick_ms_p99": 1.5 + 0.1 * v,
            "realtime_factor": 2.0,
        }
        for v in (0.5, 1.0, 1.5)
    ]
    return {
        "profile": "a1",
        "tick_ms_median": 0.9,
        "tick_ms_p99": 1.65,
        "realtime_factor": 2.0,
        "speeds": speeds,
    }


def test_sweep_figure_draws_success_against_speed_per_terrain_with_the_papers_and_the_learned_speeds():
    fig = sweep_figure(a_sweep(learned=True))
    (ax,) = fig.axes
    assert "(m/s)" in ax.get_xlabel() and "(%)" in ax.get_ylabel()
    texts = legend_texts(fig)
    assert {"asphalt", "rock", "paper's max safe speed", "learned policy's mean speed"} <= set(texts)
    by_label = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(by_label["rock"].get_ydata(), [100.0, 20.0, 0.0])
    vertical = {float(line.get_xdata()[0]) for line in ax.get_lines() if len(set(line.get_xdata())) == 1}
    assert {PAPER_MAX_SAFE_SPEED_MPS["asphalt"], PAPER_MAX_SAFE_SPEED_MPS["rock"], 1.2} <= vertical
    # the learned speed sits on asphalt's line: between 100 % at 1.0 and 60 % at 1.5 m/s
    star = next(line for line in ax.get_lines() if line.get_marker() == "*")
    assert star.get_xdata()[0] == 1.2 and star.get_ydata()[0] == pytest.approx(84.0)


def test_a_sweep_without_a_learned_policy_has_no_learned_marker():
    fig = sweep_figure(a_sweep(learned=False))
    assert "learned policy's mean speed" not in legend_texts(fig)
    assert not [line for line in fig.axes[0].get_lines() if line.get_marker() == "*"]


def test_trail_figure_has_one_labelled_row_per_run_terrain_bands_and_failures_by_cause():
    report = a_trail_report()
    fig = path_plot(report)
    assert len(fig.axes) == len(report.runs) == 2
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert titles[0].startswith("fixed-slow · seed 0") and titles[1].startswith("learned:policy.pt · seed 1")
    assert all(ax.get_ylabel() == "y (m)" for ax in fig.axes)
    assert fig.axes[-1].get_xlabel() == "distance along the trail (m)"
    texts = legend_texts(fig)
    assert set(load_trail("mixed_short").terrains()) <= set(texts)
    assert {"failure: fall", "failure: stuck"} <= set(texts) and "failure: off_trail" not in texts
    # the band over the gravel segment (12–18 m) has gravel's RUGD colour
    gravel = np.array(load_catalogue()["gravel"].rugd_color) / 255
    band = next(p for p in fig.axes[0].patches if p.get_x() == pytest.approx(12.0))
    np.testing.assert_allclose(band.get_facecolor()[:3], gravel)


def test_perf_figures_plot_tracking_and_tick_time_per_commanded_speed():
    report = a_perf_report()
    tracking = perf_tracking_figure(report)
    speed_ax, error_ax = tracking.axes
    assert (
        "(m/s)" in speed_ax.get_xlabel()
        and "(m/s)" in speed_ax.get_ylabel()
        and "(%)" in error_ax.get_ylabel()
    )
    measured = next(line for line in speed_ax.get_lines() if line.get_label().startswith("measured"))
    np.testing.assert_allclose(measured.get_ydata(), [0.475, 0.95, 1.425])
    timing = perf_timing_figure(report)
    tick_ax, rtf_ax = timing.axes
    assert "(ms)" in tick_ax.get_ylabel() and "(sim s / wall s)" in rtf_ax.get_ylabel()
    assert {"median", "99th percentile", "control period (2.5 ms)"} <= set(legend_texts(timing))


def test_training_curves_come_from_the_log_keeping_a_resumed_epochs_last_entry(tmp_path):
    log = MetricsLog(tmp_path / "policy.log.jsonl")
    for row in (
        {"epoch": 1, "train_mse": 0.3, "val_mse": 0.4},
        {"epoch": 2, "train_mse": 0.2, "val_mse": None},
    ):
        log.write(row["epoch"], row)
    log.write(2, {"epoch": 2, "train_mse": 0.1, "val_mse": 0.25})  # resumed: epoch 2 again
    rows = read_metrics_log(tmp_path / "policy.log.jsonl")
    assert len(rows) == 3
    fig = training_curves_figure(rows)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "epoch" and "(m/s)²" in ax.get_ylabel()
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == {"train", "validation"}
    np.testing.assert_allclose(lines["train"].get_ydata(), [0.3, 0.1])
    np.testing.assert_allclose(lines["validation"].get_ydata(), [0.4, 0.25])
    pretrain = training_curves_figure([{"epoch": 1, "loss": 2.0, "miou": 0.3, "pixel_accuracy": 0.7}])
    assert [ax.get_ylabel() for ax in pretrain.axes] == ["loss (cross-entropy)", "score (0 to 1)"]


def test_a_training_log_line_that_is_no_json_object_is_named(tmp_path):
    (tmp_path / "bad.log.jsonl").write_text('{"epoch": 1}\n[1, 2]\n')
    with pytest.raises(ValueError, match=r"bad.log.jsonl:2: expected a JSON object"):
        read_metrics_log(tmp_path / "bad.log.jsonl")


def test_speed_map_figure_has_a_frame_and_a_map_per_policy_and_one_colour_bar_in_mps():
    rng = np.random.default_rng(0)
    images = rng.integers(0, 256, (2, 48, 64, 3), dtype=np.uint8)
    maps = rng.uniform(0.5, 2.0, (2, 12, 16))
    columns = [
        SpeedMapColumn("hidden", maps, np.array([0.7, 1.4])),
        SpeedMapColumn("scratch", maps, np.array([1.0, 1.1]), 0.5),
    ]
    fig = speed_map_figure(images, columns, commands_mps=[0.8, 1.5])
    assert len(fig.axes) == 2 * 3 + 1  # frames × (frame, hidden, scratch) and the colour bar
    assert fig.axes[-1].get_ylabel() == "speed (m/s)"
    titles = [ax.get_title() for ax in fig.axes[:6]]
    assert titles[:3] == ["frame · demonstrator 0.80 m/s", "hidden · 0.70 m/s", "scratch · 1.00 m/s"]
    with pytest.raises(ValueError, match="scratch"):
        SpeedMapColumn("scratch", maps, np.array([1.0]))


def test_demonstrations_figure_titles_each_frame_with_its_command():
    images = np.zeros((5, 24, 32, 3), np.uint8)
    fig = demonstrations_figure(images, [0.5, 0.75, 1.0, 1.25, 1.5], columns=4)
    assert len(fig.axes) == 8  # two rows of four, the last three empty
    assert [ax.get_title() for ax in fig.axes[:5]] == [
        f"command {v:.2f} m/s" for v in (0.5, 0.75, 1.0, 1.25, 1.5)
    ]


def test_save_figure_writes_a_png_pillow_opens_at_the_figure_size_and_an_svg_beside_it(tmp_path):
    fig = new_figure(4.0, 3.0)
    fig.add_subplot().plot([0, 1], [0, 1])
    png, svg = save_figure(fig, tmp_path / "sub" / "plot.png")
    assert (png.name, svg.name) == ("plot.png", "plot.svg")
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size == (600, 450)  # 150 dpi
    assert "<svg" in svg.read_text()


def test_images_round_trip_through_pillow_and_a_bad_file_is_named(tmp_path):
    rgb = np.random.default_rng(1).integers(0, 256, (6, 5, 3), dtype=np.uint8)
    write_png(tmp_path / "a" / "rgb.png", rgb)
    with Image.open(tmp_path / "a" / "rgb.png") as im:
        np.testing.assert_array_equal(np.asarray(im), rgb)
    back = read_image(tmp_path / "a" / "rgb.png")
    np.testing.assert_array_equal(back, rgb)
    assert back.flags.writeable  # a frame read is the caller's to change (torch needs that)
    Image.fromarray(rgb).convert("P").save(tmp_path / "palette.png")  # a palette PNG reads as RGB
    assert read_image(tmp_path / "palette.png").shape == (6, 5, 3)
    grey = rgb[..., 0]
    write_png(tmp_path / "grey.png", grey)
    np.testing.assert_array_equal(read_image(tmp_path / "grey.png"), grey)
    (tmp_path / "junk.png").write_bytes(b"GIF89a not really")
    with pytest.raises(ImageReadError, match=r"junk\.png"):
        read_image(tmp_path / "junk.png")
    with pytest.raises(ValueError, match="uint8"):
        write_png(tmp_path / "f.png", rgb.astype(float))


def test_redraw_draws_every_stored_report_of_a_folder_and_skips_runs_and_other_json(tmp_path):
    shutil.copy(RESULTS / "history" / "sweep_learned" / "sweep.json", tmp_path / "sweep.json")
    (tmp_path / "trail").mkdir()
    (tmp_path / "trail" / "trail.json").write_text(json.dumps(a_trail_report().to_json()))
    (tmp_path / "trail" / "runs").mkdir()
    (tmp_path / "trail" / "runs" / "old.json").write_text(json.dumps(a_trail_report().to_json()))
    (tmp_path / "perf.json").write_text(json.dumps(a_perf_report()))
    (tmp_path / "env_perf.json").write_text('{"step_ms_median": 3.0}')
    MetricsLog(tmp_path / "policy.log.jsonl").write(1, {"epoch": 1, "train_mse": 0.2, "val_mse": 0.3})
    written = redraw_results(tmp_path)
    names = sorted(str(p.relative_to(tmp_path)) for p in written)
    stems = ["perf_timing", "perf_tracking", "policy_curves", "sweep", "trail/trail_paths"]
    assert names == sorted(f"{s}{suffix}" for s in stems for suffix in (".png", ".svg"))
    assert report_kind({"step_ms_median": 3.0}) is None


def test_report_redraw_command_lists_the_files_it_wrote(tmp_path, capsys):
    shutil.copy(RESULTS / "history" / "sweep_moss.json", tmp_path / "sweep_moss.json")
    assert main(["report", "redraw", str(tmp_path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == [
        str(tmp_path / "sweep_moss.png"),
        str(tmp_path / "sweep_moss.svg"),
    ]
    assert main(["report", "redraw", str(tmp_path / "nowhere")]) == 2
    assert "no results folder" in capsys.readouterr().err


def test_a_written_report_names_its_version_and_reads_back_as_one_stored_without_it(tmp_path):
    import semloco
    from semloco.bench.report import write_report

    stored = json.loads((RESULTS / "history" / "sweep_moss.json").read_text())
    assert "semloco_version" not in stored  # written before reports named their version
    write_report(tmp_path, "sweep_moss", stored)
    written = json.loads((tmp_path / "sweep_moss.json").read_text())
    assert written.pop("provenance")["semloco_version"] == semloco.__version__
    assert written == {"semloco_version": semloco.__version__, **stored}
    assert SweepReport.from_json(written) == SweepReport.from_json(stored)
    assert [p.name for p in redraw_results(tmp_path)] == ["sweep_moss.png", "sweep_moss.svg"]


def test_the_trail_report_counts_failure_causes_per_policy_by_kind_and_terrain():
    grass_fall = Failure("fall", "trunk tipped over", 8.0, t_s=10.0, terrain="grass", cause="bump")
    stuck = Failure("stuck", "gained 0.9 m in 6 s", 12.0, t_s=20.0, terrain="deep_grass")
    runs = (
        a_run("fixed-fast", 0, (stuck, grass_fall, stuck)),
        a_run("fixed-fast", 1, (stuck,)),
        a_run("fixed-slow", 0, ()),
    )
    fast, slow = summarize(runs)
    assert fast.failure_causes == {"stuck on deep_grass": 3, "fall on grass": 1}
    assert list(fast.failure_causes) == ["stuck on deep_grass", "fall on grass"]  # most first
    assert slow.failure_causes == {}
    assert fast.fall_causes == {"bump on grass": 1} and slow.fall_causes is None
    report = TrailReport(
        trail="paper_test_trail", repeats=2, workers=1, wall_s=2.0, summary=(fast, slow), runs=runs
    )
    text = format_trail(report)
    assert (
        "| fixed-fast | stuck on deep_grass: 3, fall on grass: 1 | bump on grass: 1 "
        "| bumps at speed (grass, gravel) |" in text
    )
    assert "| fixed-slow | none | — | none |" in text
    assert TrailReport.from_json(report.to_json()) == report


def test_a_trail_report_without_failures_has_no_causes_table():
    report = TrailReport(
        trail="mixed_short",
        repeats=1,
        workers=1,
        wall_s=2.0,
        summary=summarize((a_run("oracle", 0, ()),)),
        runs=(a_run("oracle", 0, ()),),
    )
    assert "Failure causes" not in format_trail(report)
