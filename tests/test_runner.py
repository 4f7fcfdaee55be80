"""The benchmark runner: fresh processes, results in spec order, stored and resumed safely."""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass

import pytest

from semloco.bench.results import JsonRecord
from semloco.bench.runner import run_all, run_specs
from semloco.bench.sweep import run_sweep
from semloco.bench.sweep_report import write_sweep_report


@dataclass(frozen=True)
class Square:
    x: int

    @property
    def slug(self) -> str:
        return f"x{self.x}"


def square(spec: Square, scale: int) -> dict:
    return {"x": spec.x, "value": spec.x * spec.x * scale, "pid": os.getpid()}


@dataclass(frozen=True, kw_only=True)
class SquareResult(JsonRecord):
    x: int
    value: int

    def __post_init__(self) -> None:
        if self.value != self.x * self.x:
            raise ValueError(f"{self.value} is not the square of {self.x}")


def typed_square(spec: Square) -> SquareResult:
    return SquareResult(x=spec.x, value=spec.x * spec.x)


def test_runs_each_spec_in_its_own_process_and_keeps_spec_order(tmp_path):
    specs = [Square(i) for i in range(4)]
    results = run_all(square, specs, args=(3,), workers=2, run_dir=tmp_path)
    assert [r["value"] for r in results] == [0, 3, 12, 27]
    assert len({r["pid"] for r in results} | {os.getpid()}) == 5  # one fresh process per run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x0.json", "x1.json", "x2.json", "x3.json"]


def test_stored_results_are_reused_only_for_the_same_spec_and_arguments(tmp_path):
    specs = [Square(1), Square(2)]
    first = run_all(square, specs, args=(1,), run_dir=tmp_path)
    seen = []
    again = run_all(square, specs, args=(1,), run_dir=tmp_path, progress=seen.append)
    assert again == first and seen == []  # nothing re-run
    (tmp_path / "x2.json").write_text('{"key": {"form')  # a write cut short by a crash
    rescaled = run_all(square, specs, args=(10,), run_dir=tmp_path, progress=seen.append)
    assert [r["value"] for r in rescaled] == [10, 40] and len(seen) == 2
    stored = json.loads((tmp_path / "x1.json").read_text())
    assert stored["key"]["args"] == [10] and stored["result"]["value"] == 10


def test_typed_runs_come_back_as_records_and_a_stored_result_they_refuse_is_run_again(tmp_path):
    specs = [Square(2), Square(3)]
    first = run_specs(typed_square, specs, SquareResult, run_dir=tmp_path)
    assert first.results == (SquareResult(x=2, value=4), SquareResult(x=3, value=9))
    stored = json.loads((tmp_path / "x3.json").read_text())
    assert stored["result"] == {"x": 3, "value": 9}  # stored as the record's JSON
    (tmp_path / "x3.json").write_text(json.dumps({**stored, "result": {"x": 3, "value": 10}}))
    seen = []
    again = run_specs(typed_square, specs, SquareResult, run_dir=tmp_path, progress=seen.append)
    assert again.results == first.results and seen == [SquareResult(x=3, value=9)]


def test_bad_runner_input_is_named():
    with pytest.raises(ValueError, match="workers must be ≥ 1"):
        run_all(square, [Square(1)], args=(1,), workers=0)
    with pytest.raises(ValueError, match="share a name"):
        run_all(square, [Square(1), Square(1)], args=(1,))


def test_sweep_stores_its_trials_and_resumes(tmp_path):
    kw = {"terrains": ["asphalt"], "speeds": [1.5], "trials": 1, "run_dir": tmp_path}
    seen = []
    first = run_sweep(progress=seen.append, **kw)
    assert len(seen) == 1 and first.terrains["asphalt"].success_rate == {"1.5": 1.0}
    again = run_sweep(progress=seen.append, **kw)
    assert len(seen) == 1 and again.runs == first.runs
    assert (tmp_path / "asphalt-1.5mps-trial0.json").exists()
    write_sweep_report(first, tmp_path / "report")
    assert {p.name for p in (tmp_path / "report").iterdir()} == {
        "sweep.json",
        "sweep.csv",
        "sweep.md",
        "sweep.png",
        "sweep.svg",
    }


def test_a_stored_trail_run_is_walked_again_for_another_mpc_horizon_or_an_unkeyed_controller(tmp_path):
    import semloco
    from semloco.bench.trail import run_trail_bench
    from semloco.config import settings_digest
    from semloco.control import ControllerConfig, MpcConfig

    kw = {"trail": "grass", "repeats": 1, "max_episode_s": 0.5, "out": tmp_path}
    first = run_trail_bench(["fixed-slow"], **kw)
    walked = []
    same = run_trail_bench(["fixed-slow"], controller_config=ControllerConfig(), progress=walked.append, **kw)
    assert walked == [] and same.runs == first.runs  # the env's defaults, given by name: reused
    shorter = ControllerConfig(mpc=dataclasses.replace(MpcConfig(), horizon_steps=5))
    again = run_trail_bench(["fixed-slow"], controller_config=shorter, progress=walked.append, **kw)
    assert (
        len(walked) == 1 and again.runs[0].controller == settings_digest(shorter) != first.runs[0].controller
    )
    (stored_path,) = (tmp_path / "runs").iterdir()
    stored = json.loads(stored_path.read_text())
    assert stored["key"]["spec"]["controller"] == settings_digest(shorter)
    assert stored["semloco_version"] == semloco.__version__
    # a run stored before the controller was keyed: walked again, not reused and no error
    del stored["key"]["spec"]["controller"], stored["result"]["controller"]
    stored_path.write_text(json.dumps(stored))
    run_trail_bench(["fixed-slow"], controller_config=shorter, progress=walked.append, **kw)
    assert len(walked) == 2
