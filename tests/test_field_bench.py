"""``semloco bench field``: typed runs, their summary and table, the paths figure, and a walk."""

from __future__ import annotations

import json

import pytest
from matplotlib.figure import Figure

from semloco.bench.field import FIELDS, format_field, run_field_bench, summarize
from semloco.bench.field_results import FieldReport, FieldResult
from semloco.bench.figures.fields import field_paths_figure
from semloco.cli import main
from semloco.sim.failures import Failure
from semloco.terrain.field import load_field


def _run(policy, seed, reached=True, failures=(), field="open_meadow", time_s=60.0):
    return FieldResult(
        field=field, policy=policy, seed=seed, terrain_seed=2_000_000_000 + seed, profile="a1",
        reached=reached, time_s=time_s, failures=len(failures), failure_log=tuple(failures),
        path_length_m=31.0, straight_m=30.0, energy_j=2500.0,
        path_x_m=(3.0, 10.0, 32.0), path_y_m=(9.0, 9.5, 9.0),
    )  # fmt: skip


def test_a_field_result_refuses_a_failure_count_its_log_does_not_hold():
    with pytest.raises(ValueError, match="failures = 2 but the log holds 0"):
        FieldResult(**{**_run("p", 0).__dict__, "failures": 2})
    with pytest.raises(ValueError, match="differ in length"):
        FieldResult(**{**_run("p", 0).__dict__, "path_y_m": (1.0,)})


def test_the_summary_times_only_the_runs_that_reached_the_goal_and_counts_failure_kinds():
    stuck = Failure("stuck", "moved 0.3 m in 6 s", 12.0, t_s=40.0, terrain="deep_grass", y_m=9.0)
    off = Failure("off_field", "walked off", 2.0, t_s=5.0, terrain="grass", y_m=0.1)
    runs = (
        _run("navigator:/x/p.pt", 0, time_s=50.0),
        _run("navigator:/x/p.pt", 1, time_s=70.0, failures=(stuck,)),
        _run("straight-to-goal:/x/p.pt", 0, reached=False, time_s=300.0, failures=(stuck, off)),
    )
    nav, straight = summarize(runs)
    assert (nav.runs, nav.reached, nav.time_s_mean, nav.time_s_std) == (2, 2, 60.0, 10.0)
    assert nav.failures_per_run == (0, 1) and nav.failure_kinds == {"stuck": 1}
    assert straight.reached == 0 and straight.time_s_mean is None
    assert straight.failure_kinds == {"stuck": 1, "off_field": 1}
    report = FieldReport(
        profile="a1", repeats=2, fields=("open_meadow",),
        policies=("navigator:/x/p.pt", "straight-to-goal:/x/p.pt"),
        wall_s=1.0, summary=(nav, straight), runs=runs,
    )  # fmt: skip
    assert FieldReport.from_json(json.loads(json.dumps(report.to_json()))) == report
    table = format_field(report)
    assert "| open_meadow | navigator:p.pt | 60.0 ± 10.0 | 0, 1 | 1 stuck |" in table
    assert "| straight-to-goal:p.pt | ∞ (not reached) | 2 | 1 stuck, 1 off_field |" in table
    fig = field_paths_figure(report, {"open_meadow": load_field("open_meadow")})
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert {"navigator:/x/p.pt", "straight-to-goal:/x/p.pt"} <= set(labels)


def test_the_default_fields_load_and_bad_arguments_fail_before_walking(tmp_path, capsys):
    for name in FIELDS:
        load_field(name)
    with pytest.raises(ValueError, match="unknown field 'nowhere'"):
        run_field_bench(["field-planner"], ["nowhere"])
    with pytest.raises(ValueError, match="unknown policy 'teleport'"):
        run_field_bench(["teleport"], ["open_meadow"])
    assert main(["bench", "field", "--policies", " ,", "--out", str(tmp_path)]) == 2
    assert "--policies is empty" in capsys.readouterr().err


def test_the_planner_walks_a_small_field_to_its_goal_and_the_stored_run_is_reused(tmp_path):
    field = tmp_path / "tiny.toml"
    field.write_text(
        'size_m = [10.0, 6.0]\ncell_m = 2.0\ndefault = "asphalt"\nstart = [2.0, 3.0]\ngoal = [8.0, 3.0]\n'
    )
    report = run_field_bench(["field-planner"], [str(field)], repeats=1, out=tmp_path / "out")
    (run,) = report.runs
    assert run.reached and run.failures == 0 and run.terrain_seed == 2_000_000_000
    assert 4.0 < run.path_length_m < 7.0 and run.time_s < 15.0 and run.energy_j > 0
    assert (tmp_path / "out" / "field.md").is_file() and (tmp_path / "out" / "field.png").is_file()
    again = run_field_bench(["field-planner"], [str(field)], repeats=1, out=tmp_path / "out")
    assert again.runs == report.runs  # read back from out/runs, not walked again
