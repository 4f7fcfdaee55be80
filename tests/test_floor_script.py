"""benchmarks/floor.py: a policy's failures per km pooled over stored trail runs."""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STORED = ROOT / "docs" / "results" / "history" / "trail_round5" / "trail.json"


def _script():
    spec = importlib.util.spec_from_file_location("floor", ROOT / "benchmarks" / "floor.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _runs(policy: str) -> list[dict]:
    return [r for r in json.loads(STORED.read_text())["runs"] if r["policy"] == policy]


def _store(folder: Path, runs: list[dict]) -> Path:
    folder.mkdir(parents=True)
    for r in runs:
        (folder / f"{r['policy'].replace(':', '_').replace('/', '_')}-seed{r['seed']}.json").write_text(
            json.dumps({"key": {}, "result": r})
        )
    return folder


def test_runs_in_two_folders_are_pooled_and_a_seed_in_both_is_counted_once(tmp_path):
    oracle = _runs("oracle")  # three seeds, one failure among them
    a = _store(tmp_path / "a", oracle[:2])
    b = _store(tmp_path / "b", oracle[1:])
    out = tmp_path / "floor.json"
    _script().main([str(a), str(b), "--policies", "oracle", "--out", str(out)])
    got = json.loads(out.read_text())["policies"]["oracle"]
    assert [r["seed"] for r in got["run_list"]] == [0, 1, 2]
    assert got["failures"] == sum(r["failures"] for r in oracle) == 1
    walked = sum(r["walked_m"] for r in got["run_list"])
    assert got["km"] == pytest.approx(walked / 1000.0, abs=1e-3)
    assert got["low_per_km"] < got["per_km"] < got["high_per_km"]
    assert sum(len(r["failure_log"]) for r in got["run_list"]) == 1
    assert got["by_trail"]["paper_test_trail"]["runs"] == 3


def test_runs_walked_with_other_controller_settings_are_not_pooled(tmp_path):
    runs = _runs("fixed-slow")
    runs[1] = dict(runs[1], controller="0123456789abcdef")
    folder = _store(tmp_path / "runs", runs)
    with pytest.raises(SystemExit, match="controller"):
        _script().main([str(folder), "--policies", "fixed-slow", "--out", str(tmp_path / "f.json")])


def test_a_policy_with_no_stored_run_is_named(tmp_path):
    folder = _store(tmp_path / "runs", _runs("fixed-slow"))
    with pytest.raises(SystemExit, match="fixed-fast"):
        _script().main(
            [str(folder), "--policies", "fixed-slow,fixed-fast", "--out", str(tmp_path / "f.json")]
        )
