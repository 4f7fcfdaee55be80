"""Named, versioned suites: a protocol as data, its version, its report, and results of two
versions refused for comparison."""

import dataclasses
import json

import pytest

from semloco.bench.suite import list_suites, load_suite, run_suite, suite_version
from semloco.cli import main
from semloco.control import ControllerConfig, MpcConfig

TINY = """
description = "a trail, one sweep cell and a field, small"

[trail]
trails = ["course_asphalt"]
repeats = 1

[sweep]
terrains = ["asphalt"]
speeds_mps = [1.0]
trials = 1

[field]
fields = ["FIELD"]
repeats = 1
"""


@pytest.fixture
def tiny(tmp_path):
    field = tmp_path / "tiny_field.toml"
    field.write_text(
        'size_m = [10.0, 6.0]\ncell_m = 2.0\ndefault = "asphalt"\nstart = [2.0, 3.0]\ngoal = [8.0, 3.0]\n'
    )
    path = tmp_path / "tiny-v1.toml"
    path.write_text(TINY.replace("FIELD", str(field)))
    return path


def test_the_shipped_suites_load_with_the_papers_parts():
    assert {"paper-v1", "fields-v1"} <= set(list_suites())
    paper = load_suite("paper-v1")
    assert list(paper.parts) == ["trail", "unseen", "sweep"]
    assert paper.parts["trail"] == {"trails": ["paper_test_trail"], "repeats": 3}
    assert paper.parts["sweep"]["terrains"] == ["rock", "gravel", "grass", "asphalt"]
    assert list(load_suite("fields-v1").parts) == ["field"]


def test_a_bad_suite_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"unknown suite 'paper-v9'; known: .*paper-v1"):
        load_suite("paper-v9")
    bad = tmp_path / "bad.toml"
    bad.write_text('[trail]\ntrails = ["mixed_short"]\nrepeat = 3\n')
    with pytest.raises(ValueError, match=r"\[trail\] unknown keys \['repeat'\], missing keys \['repeats'\]"):
        load_suite(bad)
    bad.write_text('[trail]\ntrails = ["mixed_short"]\nrepeats = 0\n')
    with pytest.raises(ValueError, match="repeats must be a whole number ≥ 1"):
        load_suite(bad)


def test_the_version_changes_with_what_changes_the_numbers(tiny):
    suite = load_suite(tiny)
    base = suite_version(suite, "a1")
    assert base.startswith("tiny-v1+") and base == suite_version(
        suite, "a1", ControllerConfig(control_dt_s=0.0025)
    )
    shorter = ControllerConfig(mpc=dataclasses.replace(MpcConfig(), horizon_steps=5))
    assert suite_version(suite, "a1", shorter) != base
    assert suite_version(suite, "ideal") != base
    tiny.write_text(tiny.read_text().replace("repeats = 1\n", "repeats = 2\n", 1))
    assert suite_version(load_suite(tiny), "a1") != base


def test_a_suite_runs_its_parts_and_writes_its_figures_with_intervals(tiny, tmp_path):
    data = run_suite(tiny, ["fixed-fast"], tmp_path / "out")
    figures = data["figures"]
    (row,) = figures["trail"]["course_asphalt"]
    assert row["policy"] == "fixed-fast" and row["failures"] == 0 and row["failures_per_km_high"] > 0
    cell = figures["sweep"]["asphalt"]["speeds"]["1.0"]
    assert cell["success_rate"] == 1.0 and cell["success_low"] < 1.0 == cell["success_high"]  # Wilson, 1 of 1
    (walk,) = figures["field"]
    assert walk["reached"] == 1 and walk["runs"] == 1
    stored = json.loads((tmp_path / "out" / "suite.json").read_text())
    assert (
        stored["version"] == data["version"]
        and stored["provenance"]["settings"]["version"] == data["version"]
    )
    assert "# Suite tiny-v1 (tiny-v1+" in (tmp_path / "out" / "suite.md").read_text()
    walked = []
    again = run_suite(tiny, ["fixed-fast"], tmp_path / "out", progress=walked.append)
    assert walked == [] and again["figures"] == figures  # every part read back


def test_results_of_two_suite_versions_are_not_compared(tiny, tmp_path, capsys):
    run_suite(tiny, ["fixed-fast"], tmp_path / "a")
    assert main(["report", "compare", str(tmp_path / "a"), str(tmp_path / "a")]) == 0
    assert "| fixed-fast | 1 / 1 |" in capsys.readouterr().out
    other = json.loads((tmp_path / "a" / "suite.json").read_text())
    other["version"] = "tiny-v1+000000000000"
    (tmp_path / "b" / "trail").mkdir(parents=True)
    (tmp_path / "b" / "suite.json").write_text(json.dumps(other))
    (tmp_path / "b" / "trail" / "course_asphalt").symlink_to(tmp_path / "a" / "trail" / "course_asphalt")
    assert main(["report", "compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 1
    assert "suite version: tiny-v1+" in capsys.readouterr().err


def test_a_partial_run_says_so_and_the_leaderboard_is_generated_from_stored_results(tiny, tmp_path):
    partial = run_suite(tiny, ["fixed-fast"], tmp_path / "p", parts=["trail"])
    assert partial["parts_missing"] == ["sweep", "field"] and list(partial["figures"]) == ["trail"]
    with pytest.raises(ValueError, match=r"has no parts \['unseen'\]"):
        run_suite(tiny, ["fixed-fast"], tmp_path / "p", parts=["unseen"])
    page = tmp_path / "leaderboard.md"
    assert main(["report", "leaderboard", str(tmp_path / "p"), "--out", str(page)]) == 0
    text = page.read_text()
    assert text.startswith("# Leaderboard\n") and f"## Suite tiny-v1 ({partial['version']})" in text
    assert "**Partial result**: the parts ['sweep', 'field'] were not run." in text
    assert "| fixed-fast | 1.0" not in text and "| fixed-fast |" in text
    with pytest.raises(ValueError, match="not a suite result"):
        from semloco.bench.leaderboard import load_suite_result

        (tmp_path / "x.json").write_text("{}")
        load_suite_result(tmp_path / "x.json")


def test_a_new_policy_is_placed_against_a_stored_suite_result(tiny, tmp_path, capsys):
    run_suite(tiny, ["fixed-slow"], tmp_path / "board", parts=["trail"])
    args = ["bench", "suite", str(tiny), "--parts", "trail", "--policies", "fixed:1.2"]
    assert main([*args, "--out", str(tmp_path / "mine"), "--against", str(tmp_path / "board")]) == 0
    out = capsys.readouterr().out
    assert f"Against {tmp_path / 'board'}:" in out and "| fixed:1.2 / fixed-slow | 1 / 1 |" in out
