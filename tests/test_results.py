"""Typed benchmark results: JSON round trips, stored results of earlier versions, the report files."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from PIL import Image

import semloco
from semloco.bench.report import csv_text, markdown_table, write_report
from semloco.bench.results import (
    LearnedSpeedCell,
    SweepCell,
    SweepReport,
    SweepTrial,
    TrailReport,
    TrailResult,
    WedgeReport,
    WedgeResult,
    WedgeSummary,
)
from semloco.bench.runner import load_stored, run_all, run_key, spec_fields
from semloco.bench.sweep import sweep_cell
from semloco.bench.sweep_report import format_sweep, sweep_csv, sweep_markdown, write_sweep_report
from semloco.bench.trail import TrailRun, run_one
from semloco.bench.trail_report import write_trail_report
from semloco.envs.config import EnvConfig
from semloco.sim.failures import Failure

RESULTS = Path(__file__).parents[1] / "docs" / "results"


def load(name: str) -> dict:
    return json.loads((RESULTS / name).read_text())


def through_json(record):
    return type(record).from_json(json.loads(json.dumps(record.to_json())))


def a_wedge_run() -> WedgeResult:
    return WedgeResult(
        trail="course_gravel",
        speed_mps=0.95,
        seed=0,
        physics="abc",
        distance_m=10.2,
        wedges=1,
        failures=1,
        failure_log=(Failure("fall", "trunk tipped over", 4.5, t_s=3.0, terrain="gravel"),),
        peak_foot_force_n=612.5,
        wall_s=3.1,
    )


@pytest.mark.parametrize("name", ["history/trail/trail.json", "history/trail/learned_seeds.json"])
def test_stored_trail_reports_load_and_write_back_the_same_json(name):
    data = load(name)
    report = TrailReport.from_json(data)
    assert report.to_json() == data
    assert all(isinstance(f, Failure) for r in report.runs for f in r.failure_log)
    assert report.summary[0].policy == report.runs[0].policy


@pytest.mark.parametrize(
    "name", ["history/sweep.json", "history/sweep_moss.json", "history/sweep_learned/sweep.json"]
)
def test_stored_sweep_reports_load_and_write_back_the_same_json(name):
    data = load(name)
    report = SweepReport.from_json(data)
    data.pop("note", None)  # written by hand beside the report: no field of the record
    assert report.to_json() == data
    assert all(isinstance(cell, SweepCell) for cell in report.terrains.values())


def test_stored_reports_give_the_stored_report_files_byte_for_byte_and_their_figures(tmp_path):
    write_trail_report(TrailReport.from_json(load("history/trail/trail.json")), tmp_path / "trail")
    write_sweep_report(SweepReport.from_json(load("history/sweep_learned/sweep.json")), tmp_path / "sweep")
    for folder, texts, figure in (
        ("trail", ["trail.json", "trail.csv", "trail.md"], "trail_paths"),
        ("sweep", ["sweep.json", "sweep.csv", "sweep.md"], "sweep"),
    ):
        stored = RESULTS / "history" / ("sweep_learned" if folder == "sweep" else folder)
        for name in texts:
            written = (tmp_path / folder / name).read_bytes()
            if name.endswith(".json"):  # two additions: the version that wrote it, first, and the provenance
                version = f'\n  "semloco_version": {json.dumps(semloco.__version__)},'.encode()
                assert written.startswith(b"{" + version), name
                data = json.loads(written)
                assert list(data)[-1] == "provenance" and data.pop("provenance")["versions"]["python"]
                written = json.dumps(data, indent=2).encode().replace(version, b"", 1)
            assert written == (stored / name).read_bytes(), name
        with Image.open(tmp_path / folder / f"{figure}.png") as im:
            assert im.format == "PNG"
        assert "<svg" in (tmp_path / folder / f"{figure}.svg").read_text()


def test_a_run_judged_by_an_older_failure_rule_is_not_reused(tmp_path):
    stored = load("history/trail/trail.json")["runs"][1]
    spec = TrailRun(
        stored["policy"], stored["trail"], stored["seed"], stored["physics"], stored["checkpoint"]
    )
    key = {"format": "semloco-run-v1", "spec": spec_fields(spec), "args": [50, None]}  # no failure rule
    path = tmp_path / f"{spec.slug}.json"
    path.write_text(json.dumps({"key": key, "result": stored}))
    assert load_stored(path, run_key(spec, (50, None))) is None
    assert run_key(spec, (50, None))["failure_rule"] == EnvConfig().failure_rule()


def test_a_stored_run_of_the_same_spec_and_rule_is_reused_by_a_resumed_benchmark(tmp_path):
    stored = load("history/trail/trail.json")["runs"][1]
    spec = TrailRun(
        stored["policy"], stored["trail"], stored["seed"], stored["physics"], stored["checkpoint"]
    )
    key = run_key(spec, (50, None))  # as the runner writes it
    (tmp_path / f"{spec.slug}.json").write_text(json.dumps({"key": key, "result": stored}))
    walked = []
    (result,) = run_all(
        run_one, [spec], args=(50, None), run_dir=tmp_path, progress=walked.append, result_type=TrailResult
    )
    assert walked == [] and isinstance(result, TrailResult)  # reused, not walked again
    assert result.failures == len(result.failure_log) == stored["failures"]
    assert result.to_json() == stored


def test_a_run_stored_before_the_digests_reads_with_empty_digests():
    old = {
        k: v
        for k, v in load("history/trail/trail.json")["runs"][0].items()
        if k not in ("physics", "checkpoint")
    }
    run = TrailResult.from_json(old)
    assert (run.physics, run.checkpoint) == ("", "")
    assert run.reached_m == old["path"]["x_m"][-1]


def test_records_survive_a_json_round_trip():
    trail = TrailReport.from_json(load("history/trail/trail.json"))
    sweep = SweepReport.from_json(load("history/sweep_learned/sweep.json"))
    wedge = WedgeReport(
        trail="course_gravel",
        seeds=1,
        force_n=400.0,
        hold_s=0.05,
        wall_s=3.2,
        summary=(_wedge_row(),),
        runs=(a_wedge_run(),),
    )
    for record in (trail, trail.runs[0], trail.summary[0], sweep, sweep.runs[0], wedge, a_wedge_run()):
        assert through_json(record) == record
    without_learned = replace(sweep, learned=None)
    assert "learned" not in without_learned.to_json() and through_json(without_learned) == without_learned
    assert sweep.learned["rock"] == LearnedSpeedCell(mean_speed_mps=0.7215, failures=2)


def _wedge_row() -> WedgeSummary:
    return WedgeSummary(
        speed_mps=0.95, distance_m=10.2, wedges=1, wedges_per_100m=9.8, failures=1, failures_per_100m=9.8
    )


def test_a_failure_keeps_its_time_and_terrain_through_a_run_record():
    data = a_wedge_run().to_json()
    assert data["failure_log"] == [
        {"kind": "fall", "reason": "trunk tipped over", "x_m": 4.5, "t_s": 3.0, "terrain": "gravel"}
    ]
    assert WedgeResult.from_json(data).failure_log[0].terrain == "gravel"


def test_bad_records_are_refused_naming_the_value():
    data = load("history/trail/trail.json")["runs"][0]
    with pytest.raises(ValueError, match="'energy_j'"):
        TrailResult.from_json({k: v for k, v in data.items() if k != "energy_j"})
    with pytest.raises(ValueError, match="failures = 3 but the log holds 0"):
        TrailResult.from_json({**data, "failures": 3, "failure_log": []})
    with pytest.raises(ValueError, match="no failure, got 'fall'"):
        SweepTrial(terrain="rock", speed_mps=1.0, trial=0, success=True, failure="fall", x_m=1.0, time_s=2.0)
    with pytest.raises(ValueError, match=r"\[0, 1\].*'1.0': 1.5"):
        SweepCell(
            success_rate={"1.0": 1.5}, failures=(), max_safe_speed_mps=0.0, catalogue_max_safe_speed_mps=0.0
        )
    with pytest.raises(ValueError, match="expected a JSON object, got list"):
        SweepReport.from_json([])


def test_a_sweep_counts_falls_by_cause_and_its_table_and_csv_name_them():
    def trial(k, speed, failure=None, cause=None):
        return SweepTrial(
            terrain="rock",
            speed_mps=speed,
            trial=k,
            success=failure is None,
            failure=failure,
            cause=cause,
            x_m=3.0,
            time_s=6.0,
        )

    runs = (
        trial(0, 0.5),
        trial(1, 0.5, "fall", "slip"),
        trial(0, 1.0, "fall", "bump"),
        trial(1, 1.0, "fall", "bump"),
        trial(2, 1.0, "stuck"),
    )
    cell = sweep_cell(runs, "rock", (0.5, 1.0), 0.5)
    assert cell.fall_causes == {"bump": 2, "slip": 1}
    assert cell.failures == ("fall", "stuck")
    report = SweepReport(
        profile="a1",
        speeds_mps=(0.5, 1.0),
        trials=2,
        swing_height_m=None,
        terrains={"rock": cell},
        runs=runs,
        wall_s=1.0,
    )
    assert "| rock | 50% | 0% | 0 | fall (2 bump, 1 slip), stuck |" in format_sweep(report)
    lines = sweep_csv(report).splitlines()
    assert (
        lines[0].endswith(",cause") and lines[2].endswith(",slip") and lines[5].endswith("stuck,3.000,6.00,")
    )
    assert through_json(report) == report
    with pytest.raises(ValueError, match="cause 'slip' needs a fall"):
        trial(3, 0.5, "stuck", "slip")


def test_a_sweep_reports_heading_says_who_steered_and_a_stored_one_without_steering_says_nothing():
    data = load("sweep_round6/unsteered/whole/sweep.json")
    old = SweepReport.from_json(data)
    assert old.steering is None and "steer" not in sweep_markdown(old).splitlines()[0]
    steered = SweepReport.from_json({**data, "steering": "operator"})
    assert "steered by the operator" in sweep_markdown(steered).splitlines()[0]
    unsteered = SweepReport.from_json({**data, "steering": "none"})
    assert "with no one steering" in sweep_markdown(unsteered).splitlines()[0]


def test_a_sweep_stored_before_fall_causes_were_kept_reads_and_writes_as_it_was():
    data = load("history/sweep_learned/sweep.json")
    report = SweepReport.from_json(data)
    assert all(cell.fall_causes is None for cell in report.terrains.values())
    assert report.to_json() == data and "cause" not in sweep_csv(report).splitlines()[0]


def test_markdown_table_writes_a_header_a_rule_and_one_line_per_row():
    table = markdown_table(["speed (m/s)", "falls", "notes"], [["0.50", 0, ""], ["1.00", 2, "fell at 3 s"]])
    assert table == (
        "| speed (m/s) | falls | notes |\n|---|---|---|\n| 0.50 | 0 |  |\n| 1.00 | 2 | fell at 3 s |"
    )
    assert markdown_table(["a"], []) == "| a |\n|---|"
    with pytest.raises(ValueError, match="a row of 1 cells in a table of 2 columns"):
        markdown_table(["a", "b"], [["x"]])


def test_csv_text_quotes_where_needed_and_ends_lines_as_asked():
    assert csv_text(["policy", "seed"], [["learned:a,b.pt", 0]]) == 'policy,seed\r\n"learned:a,b.pt",0\r\n'
    assert csv_text(["ok", "failure"], [[True, None], [False, "fall"]], line_end="\n") == (
        "ok,failure\nTrue,\nFalse,fall\n"
    )


def test_write_report_writes_only_the_files_it_is_given(tmp_path):
    written = write_report(tmp_path / "r", "wedges", {"a": 1}, markdown="# t\n")
    assert [p.name for p in written] == ["wedges.json", "wedges.md"]
    stored = json.loads((tmp_path / "r" / "wedges.json").read_text())
    assert list(stored) == ["semloco_version", "a", "provenance"]
    assert (stored["semloco_version"], stored["a"]) == (semloco.__version__, 1)
    assert (
        stored["provenance"]["semloco_version"] == semloco.__version__
        and stored["provenance"]["settings"] == {}
    )
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["wedges.json", "wedges.md"]


def test_closed_loop_result_round_trips_and_refuses_a_failure_count_that_disagrees_with_its_log():
    from semloco.bench.results import ClosedLoopResult, SegmentSpeed

    fields = dict(
        trail="grass",
        r2=0.81,
        failures=1,
        failure_log=(Failure(kind="fall", reason="trunk too low", x_m=4.5, t_s=9.1, terrain="grass"),),
        time_s=40.2,
        segments=(SegmentSpeed(segment=0, terrain="grass", demonstrator_mps=0.9, policy_mps=0.85),),
    )
    record = ClosedLoopResult(**fields)
    assert ClosedLoopResult.from_json(record.to_json()) == record
    assert record.to_json()["segments"] == [
        {"segment": 0, "terrain": "grass", "demonstrator_mps": 0.9, "policy_mps": 0.85}
    ]
    with pytest.raises(ValueError, match="failures = 2 but the log holds 1"):
        ClosedLoopResult(**{**fields, "failures": 2})


def test_trail_summary_states_failures_per_km_with_their_interval_over_the_distance_walked():
    from semloco.bench.trail_report import format_trail, summarize

    results = [TrailResult.from_json(r) for r in load("history/trail/trail.json")["runs"]]
    rows = {row.policy: row for row in summarize(results)}
    fast, slow = rows["fixed-fast"], rows["fixed-slow"]
    walked_km = sum(r.reached_m - r.path.x_m[0] for r in results if r.policy == "fixed-fast") / 1e3
    assert fast.distance_km == pytest.approx(walked_km, abs=1e-3) and 0.0 < walked_km < 0.45
    assert fast.failures_per_km == pytest.approx(51 / walked_km, rel=1e-3)
    assert fast.failures_per_km_low < fast.failures_per_km < fast.failures_per_km_high
    # no failure: the rate is 0 and its interval's top the exact 3.69 / distance (95 %)
    assert slow.failures_per_km == slow.failures_per_km_low == 0.0
    assert slow.failures_per_km_high == pytest.approx(3.689 / slow.distance_km, rel=1e-3)
    report = replace(TrailReport.from_json(load("history/trail/trail.json")), summary=tuple(rows.values()))
    text = format_trail(report)
    assert "failures per km (95 %)" in text and f"{fast.failures_per_km:.2f} (" in text
