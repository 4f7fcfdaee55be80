"""benchmarks/safe_speeds.py: the catalogue's safe speeds from several long-course sweeps."""

import importlib.util
import json
import re
from pathlib import Path

import pytest

from semloco.bench.sweep import set_catalogue_value

ROOT = Path(__file__).resolve().parents[1]
STORED = ROOT / "docs" / "results" / "sweep_round6" / "unsteered" / "whole" / "sweep.json"


def _script():
    spec = importlib.util.spec_from_file_location("safe_speeds", ROOT / "benchmarks" / "safe_speeds.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _longer_rock(tmp_path: Path, failures_at_half: int) -> Path:
    """The stored sweep's rock alone, its 0.5 m/s cell walked again as 16 trials of 30 m (480 m)
    with these falls among the first trials."""
    report = json.loads(STORED.read_text())
    rock = report["terrains"]["rock"]
    trial = next(r for r in report["runs"] if r["terrain"] == "rock" and r["speed_mps"] == 0.5)
    fell = {"success": False, "failure": "fall", "cause": "bump", "failure_kinds": ["fall:bump"]}
    runs = [dict(trial, trial=i, **(fell if i < failures_at_half else {})) for i in range(16)]
    path = tmp_path / "rock.json"
    path.write_text(
        json.dumps(
            {
                **report,
                "speeds_mps": [0.5],
                "trials": 16,
                "distance_m": 480.0,
                "terrains": {"rock": rock},
                "runs": runs,
            }
        )
    )
    return path


def _crawling_grass(tmp_path: Path) -> Path:
    """The stored sweep's grass alone, its 0.5 m/s trials walking 20 of their 30 m in the time."""
    report = json.loads(STORED.read_text())
    runs = [
        dict(r, distance_m=20.0) for r in report["runs"] if r["terrain"] == "grass" and r["speed_mps"] == 0.5
    ]
    assert runs and all(not r["failure_kinds"] for r in runs)
    path = tmp_path / "grass.json"
    path.write_text(
        json.dumps(
            {**report, "speeds_mps": [0.5], "terrains": {"grass": report["terrains"]["grass"]}, "runs": runs}
        )
    )
    return path


def test_the_longest_cell_decides_and_the_catalogue_gets_the_rule_s_speed(tmp_path):
    catalogue = tmp_path / "terrains.toml"
    shipped = (ROOT / "envs" / "terrains.toml").read_text()
    catalogue.write_text(set_catalogue_value(shipped, "rock", "max_safe_speed_mps", 1.25))
    out = tmp_path / "safe.json"
    longer = _longer_rock(tmp_path, 1)
    _script().main([str(STORED), str(longer), "--out", str(out), "--write", str(catalogue)])
    result = json.loads(out.read_text())
    rock = result["classes"]["rock"]
    assert rock["cells"]["0.5"]["distance_m"] == 480.0
    assert rock["cells"]["0.5"]["report"] == str(longer)
    assert rock["cells"]["0.75"]["report"] == str(STORED)  # only the stored sweep has it
    assert rock["max_safe_speed_mps"] == 0.5  # 0.75 m/s: P(5/5) 0.15 in the stored sweep
    assert result["classes"]["deep_grass"]["max_safe_speed_mps"] == 0.75
    assert result["command"].startswith("python benchmarks/safe_speeds.py")
    section = catalogue.read_text().split("[terrain.rock]")[1].split("[terrain.")[0]
    assert re.search(r"^max_safe_speed_mps = 0.5$", section, re.M)
    assert "# " in catalogue.read_text()  # comments kept


def test_a_class_unsafe_at_its_slowest_speed_gets_zero(tmp_path):
    out = tmp_path / "safe.json"
    _script().main([str(_longer_rock(tmp_path, 9)), "--out", str(out)])
    assert json.loads(out.read_text())["classes"]["rock"]["max_safe_speed_mps"] == 0.0


def test_a_missing_report_is_named(tmp_path):
    with pytest.raises(SystemExit, match=r"no such report: .*nowhere\.json"):
        _script().main([str(tmp_path / "nowhere.json"), "--out", str(tmp_path / "o.json")])


def test_trials_short_of_their_end_make_a_class_unsafe_with_no_fall(tmp_path):
    out = tmp_path / "safe.json"
    _script().main([str(_crawling_grass(tmp_path)), "--out", str(out)])
    grass = json.loads(out.read_text())["classes"]["grass"]
    assert grass["cells"]["0.5"]["kinds"] == {"too_slow": 4}
    assert grass["cells"]["0.5"]["distance_m"] == 80.0
    assert grass["max_safe_speed_mps"] == 0.0
