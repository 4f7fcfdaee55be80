"""`semloco report compare`: whether two trail results may be compared, and the tests between
policies; every report's provenance."""

import dataclasses
import json

import pytest

from semloco.bench.compare import comparability, compare_reports, load_trail_report
from semloco.bench.results import TrailPath, TrailReport, TrailResult
from semloco.bench.trail_report import summarize, write_trail_report
from semloco.cli import main
from semloco.sim.failures import Failure


def _run(policy, seed, minutes, failures=0, physics="p1", controller="c1"):
    log = tuple(
        Failure(kind="fall", t_s=10.0 * (i + 1), x_m=5.0 * (i + 1), terrain="gravel", reason="tilt")
        for i in range(failures)
    )
    return TrailResult(
        policy=policy, trail="mixed_short", seed=seed, physics=physics, checkpoint="", terrain_seed=seed,
        profile="a1",
        steering="operator", controller=controller, trail_length_m=450.0, completed=True,
        traversal_time_s=minutes * 60.0, failures=failures, failure_log=log, mean_speed_mps=0.5,
        mean_command_mps=0.5, speed_by_terrain_mps={"gravel": 0.5}, energy_j=1.0,
        path=TrailPath(x_m=(0.0, 450.0), y_m=(0.0, 0.0)), wall_s=1.0,
    )  # fmt: skip


def _report(runs, **changes):
    runs = tuple(dataclasses.replace(r, **changes) for r in runs)
    return TrailReport(
        trail="mixed_short", profile="a1", steering="operator", repeats=3, workers=1, wall_s=1.0,
        summary=summarize(runs), runs=runs,
    )  # fmt: skip


SLOW = [_run("fixed-slow", s, 16.4 + 0.01 * s) for s in range(3)]
FAST = [_run("mine", s, 11.7 + 0.02 * s, failures=4) for s in range(3)]


def test_results_made_another_way_are_refused_with_every_reason():
    a = _report(SLOW + FAST)
    assert comparability(a, _report(SLOW)).comparable
    verdict = comparability(a, _report(SLOW, physics="p2", controller="c2"))
    assert not verdict.comparable and len(verdict.reasons) == 2
    assert verdict.reasons[0].startswith("terrain physics digest: ['p1'] against ['p2']")
    assert verdict.reasons[1].startswith("controller settings digest")


def test_two_policies_are_compared_with_their_intervals_and_tests():
    a = _report(SLOW + FAST)
    (same,) = compare_reports(a, _report(SLOW))
    assert same.a.policy == same.b.policy == "fixed-slow" and same.time_test.p_value == pytest.approx(1.0)
    (pair,) = compare_reports(a, a, [("mine", "fixed-slow")])
    assert pair.a.rate.events == 12 and pair.b.rate.events == 0
    assert pair.a.rate.distance_m == pytest.approx(1350.0)
    assert pair.failure_test.p_value < 0.001  # twelve failures against none in 1.35 km each
    assert pair.time_test.p_value == pytest.approx(0.1)  # three runs a side: 0.1 is the least p there is
    with pytest.raises(
        ValueError, match=r"no runs of policy 'nobody' in the result \(it has: fixed-slow, mine\)"
    ):
        compare_reports(a, a, [("nobody", "mine")])


def test_the_cli_prints_the_table_or_the_reasons_and_every_report_names_its_provenance(tmp_path, capsys):
    write_trail_report(_report(SLOW + FAST), tmp_path / "a")
    write_trail_report(_report(SLOW, physics="p2"), tmp_path / "b")
    stored = json.loads((tmp_path / "a" / "trail.json").read_text())
    made = stored["provenance"]
    assert made["settings"]["physics"] == ["p1"] and made["settings"]["controller"] == ["c1"]
    assert {"python", "numpy", "mujoco", "torch"} <= set(made["versions"]) and made["machine"]["cpus"] >= 1
    assert load_trail_report(tmp_path / "a").runs == _report(SLOW + FAST).runs  # readers skip the provenance
    assert (
        main(["report", "compare", str(tmp_path / "a"), str(tmp_path / "a"), "--pair", "mine", "fixed-slow"])
        == 0
    )
    out = capsys.readouterr().out
    assert "| mine / fixed-slow | 3 / 3 |" in out and "rate-ratio test" in out
    assert main(["report", "compare", str(tmp_path / "a"), str(tmp_path / "b"), "--json"]) == 1
    verdict = json.loads(capsys.readouterr().out)
    assert verdict["comparable"] is False and verdict["reasons"][0].startswith("terrain physics digest")
    assert main(["report", "compare", str(tmp_path / "a"), str(tmp_path / "nothing")]) == 2
    assert "no readable trail report" in capsys.readouterr().err
