"""`semloco bench unseen`: the paper's unseen-trail table from trail-benchmark runs."""

from __future__ import annotations

import json

import pytest
from matplotlib.figure import Figure

from semloco.bench.figures import unseen_speeds_figure
from semloco.bench.redraw import report_kind
from semloco.bench.results import TrailReport, UnseenReport
from semloco.bench.trail_report import summarize
from semloco.bench.unseen import UNSEEN_TRAILS, format_unseen, run_unseen_bench, unseen_rows
from semloco.cli import main
from semloco.sim.failures import Failure
from semloco.terrain import load_catalogue, load_trail
from test_figures import a_run


def _report(trail: str, runs) -> TrailReport:
    return TrailReport(trail=trail, repeats=2, workers=1, wall_s=1.0, summary=summarize(runs), runs=runs)


def test_each_unseen_trail_loads_and_is_walked_by_no_demonstration_or_calibration():
    catalogue = load_catalogue()
    for name in UNSEEN_TRAILS:
        trail = load_trail(name, catalogue)
        assert trail.length_m == 80.0 and set(trail.terrains()) <= set(catalogue)
    assert not set(UNSEEN_TRAILS) & {"mixed_train_a", "mixed_train_b", "mixed_val", "paper_test_trail"}


def test_rows_average_each_policy_over_its_seeds_beside_the_paper():
    fall = Failure("fall", "trunk tipped over", 8.0, t_s=10.0, terrain="grass")
    runs = (a_run("learned:/x/p.pt", 0, ()), a_run("learned:/x/p.pt", 1, (fall,)), a_run("fixed-slow", 0, ()))
    rows = unseen_rows(
        {"unseen_mud": _report("unseen_mud", runs), "mixed_short": _report("mixed_short", runs[2:])}
    )
    assert [(r.trail, r.policy, r.runs) for r in rows] == [
        ("unseen_mud", "learned:/x/p.pt", 2),
        ("unseen_mud", "fixed-slow", 1),
        ("mixed_short", "fixed-slow", 1),
    ]
    assert (
        rows[0].failures_total == 1 and rows[0].mean_speed_mps == 0.75 and rows[0].mean_speed_std_mps == 0.0
    )
    assert (rows[0].paper_terrain, rows[0].paper_length_km, rows[0].paper_mean_speed_mps) == (
        "Mud",
        0.51,
        0.59,
    )
    assert rows[2].paper_mean_speed_mps is None
    report = UnseenReport(profile="a1", repeats=2, rows=rows, wall_s=1.0)
    text = format_unseen(report)
    assert "| unseen_mud | learned:p.pt | 30 | 0.75 ± 0.00 | 1 | 0.59 (Mud, 0.51 km) |" in text
    assert "| mixed_short | fixed-slow | 30 | 0.75 ± 0.00 | 0 | — |" in text
    assert UnseenReport.from_json(json.loads(json.dumps(report.to_json()))) == report
    fig = unseen_speeds_figure(report)
    assert isinstance(fig, Figure) and fig.axes[0].get_ylabel() == "mean speed (m/s)"
    assert report_kind(report.to_json()) == "unseen"


def test_the_bench_walks_each_trail_into_its_folder_and_resumes(tmp_path):
    walked = []
    report = run_unseen_bench(
        ["fixed:1.0"], ("course_asphalt",), repeats=1, out=tmp_path, progress=walked.append
    )
    (row,) = report.rows
    assert (row.trail, row.runs, row.failures_total, row.length_m) == ("course_asphalt", 1, 0, 12.0)
    assert 0.8 < row.mean_speed_mps < 1.3 and len(walked) == 1
    for name in ("unseen.json", "unseen.md", "unseen.png", "unseen.svg", "course_asphalt/trail.json"):
        assert (tmp_path / name).is_file(), name
    again = run_unseen_bench(
        ["fixed:1.0"], ("course_asphalt",), repeats=1, out=tmp_path, progress=walked.append
    )
    assert len(walked) == 1 and again.rows == report.rows  # the stored run was reused


def test_an_unknown_trail_is_refused_before_any_walking(tmp_path, capsys):
    with pytest.raises(ValueError, match="no_such_trail"):
        run_unseen_bench(["fixed:1.0"], ("course_asphalt", "no_such_trail"), out=tmp_path)
    assert not any(tmp_path.iterdir())
    assert (
        main(
            [
                "bench",
                "unseen",
                "--policies",
                "fixed-slow",
                "--trails",
                "no_such_trail",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "no_such_trail" in capsys.readouterr().err
