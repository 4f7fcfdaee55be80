"""Fall forensics as users get them: the tick recorder, an env failure's record, its storage,
its replay, the benchmarks storing records beside their runs, and ``semloco bench explain``."""

import json
import os
import shutil
import tracemalloc
from types import SimpleNamespace

import numpy as np
import pytest

from semloco.bench.fall_rules import RULE_NAMES, UNEXPLAINED
from semloco.bench.runner import FAILURE_RECORDS_SUFFIX, KeepRecords, Stored, load_stored, run_all, store
from semloco.control.controller import ControllerMode
from semloco.control.mpc import MpcSolution
from semloco.envs.backends import UdpBackend
from semloco.envs.forensics import FailureRecords
from semloco.robot import RobotState
from semloco.sim.failures import Failure
from semloco.sim.forensics import (
    RECORD_S,
    TICK_COLUMNS,
    FailureRecord,
    RecordContext,
    load_records,
    records_bytes,
    save_records,
)
from semloco.sim.recorder import TickRecorder

FALL_TRAIL, FALL_SPEED_MPS, FALL_SEED = "rock", 1.5, 6
"""A fixed-fast walk on the rock course (terrain seed 6) that falls 3.96 s in (12 steps)."""


# --- the recorder ----------------------------------------------------------------------------------
def _fake_robot(nq=19, nv=18):
    data = SimpleNamespace(qpos=np.zeros(nq), qvel=np.zeros(nv))
    return SimpleNamespace(data=data, control_dt_s=0.0025, delivered_torque_nm=np.zeros(12))


def _fake_controller():
    diagnostics = SimpleNamespace(
        mode=ControllerMode.WALK, leg_modes=np.array([0, 1, 1, 0]), velocity_world_mps=np.zeros(3),
        ground_up_world=np.array([0.0, 0.0, 1.0]), height_m=0.28,
        mpc=MpcSolution(True, np.zeros((4, 3)), 24, 48),
    )  # fmt: skip
    solver = SimpleNamespace(iterations=6)  # `semloco.control.qp_solvers`: its last solve's count
    return SimpleNamespace(
        diagnostics=diagnostics,
        scheduler=SimpleNamespace(phase_fr_rad=1.0),
        mpc=SimpleNamespace(qp_solver=solver),
    )


def _fake_drag():
    state = SimpleNamespace(force=np.zeros((4, 3)), caught=np.zeros(4, bool), counters=np.zeros(4, np.int64))
    return SimpleNamespace(state=state)


def test_the_recorder_holds_the_last_2_s_of_ticks_oldest_first_and_allocates_once():
    robot, ctrl, drag = _fake_robot(), _fake_controller(), _fake_drag()
    rec = TickRecorder(robot, drag)
    assert rec.capacity == round(RECORD_S / 0.0025) == 800
    buffers = (rec._state, rec._tick)
    state, skill = RobotState(), None
    for k in range(5):
        robot.data.qpos[0] = k
        rec.tick(0.0025 * (k + 1), state, ctrl, skill)
    s, t = rec.snapshot()
    assert s.shape == (5, 4) and t.shape == (5, rec.layout.width("tick"))
    np.testing.assert_array_equal(s[:, 1], np.arange(5))  # base x, oldest first
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    for k in range(5, 2000):  # wraps twice
        robot.data.qpos[0] = k
        rec.tick(0.0025 * (k + 1), state, ctrl, skill)
    grown = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    assert grown < 20_000  # nothing kept per tick
    assert (rec._state, rec._tick) == buffers
    s, t = rec.snapshot()
    assert len(s) == rec.count == 800
    np.testing.assert_array_equal(s[:, 1], np.arange(1200, 2000))
    np.testing.assert_allclose(s[:, 0], 0.0025 * np.arange(1201, 2001))
    rec.reset()
    assert rec.snapshot()[0].shape == (0, 4)


def test_a_row_holds_what_acted_and_what_the_controller_believed():
    robot, ctrl, drag = _fake_robot(), _fake_controller(), _fake_drag()
    rec = TickRecorder(robot, drag)
    robot.data.qvel[:] = np.arange(18)
    robot.delivered_torque_nm[:] = 7.0
    drag.state.force[:] = [[1.0, 2.0, 0.0]] * 4
    drag.state.caught[1] = True
    rec.tick(1.0, RobotState(foot_force_n=np.array([1.0, 2.0, 3.0, 4.0])), ctrl, None)
    drag.state.counters[3] = 1  # the layer pushed the last substep
    from semloco.control import GaitSelector

    rec.tick(1.0025, RobotState(), ctrl, GaitSelector().skill(1.0))
    rec.tick(1.005, None, ctrl, None)  # a raw motor command: no controller ran
    r = FailureRecord(
        Failure("fall", "x", 0.0, t_s=1.005), RecordContext("trail", "rock", 0), rec.layout, *rec.snapshot()
    )
    np.testing.assert_array_equal(r.column("qvel")[0], np.arange(18))
    np.testing.assert_array_equal(r.column("tau_nm")[:, 0], 7.0)
    np.testing.assert_array_equal(r.column("drag_force_n")[:, :2], [[0, 0], [1, 2], [1, 2]])  # held: pushed
    np.testing.assert_array_equal(r.column("drag_caught")[:, 1], [0, 1, 1])
    np.testing.assert_array_equal(r.column("foot_force_sensed_n")[0], [1, 2, 3, 4])
    assert r.column("ctrl_mode")[0, 0] == 3 and r.column("mpc_num_variables")[0, 0] == 24
    assert np.isnan(r.column("skill")[0]).all() and r.column("skill")[1, 0] == 1.0
    np.testing.assert_array_equal(r.column("mpc_iterations")[:2, 0], [6, 6])  # the solver's count
    belief = [name for name, _ in TICK_COLUMNS[TICK_COLUMNS.index(("ctrl_mode", 1)) :]]
    assert all(np.isnan(r.column(name)[2]).all() for name in belief)
    assert r.qpos.dtype == np.float64 and r.qpos.shape == (3, 19)


def test_a_robot_keeps_no_record():
    env = SimpleNamespace(backend=SimpleNamespace(recorder=UdpBackend.recorder))
    log = FailureRecords()
    log.reset(seed=3)
    assert log.keep(Failure("fall", "estimated trunk height below 0.15 m", 0.0), env) is None
    assert log.records == [None]


# --- a walk that falls ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def fallen():
    """The env after a walk that fell, and its failure dict."""
    from semloco.envs import make_terrain_env

    env = make_terrain_env(trail=FALL_TRAIL, action_mode="speed", camera=False, terrain_seed=FALL_SEED)
    env.reset(seed=0)
    info = {}
    for _ in range(20):
        *_, terminated, _, info = env.step(np.array([FALL_SPEED_MPS, 0.0], np.float32))
        if terminated:
            break
    assert info["failure"] is not None, "the walk was meant to fall"
    yield env, info
    env.close()


def test_a_fall_keeps_2_s_of_ticks_ending_at_its_time(fallen):
    env, info = fallen
    (record,) = env.failure_records
    assert record is env.last_failure_record() and len(record) == 800
    assert record.failure == Failure.from_json(info["failure"]) and record.t_s[-1] == pytest.approx(
        info["failure"]["t_s"], abs=1e-9
    )
    np.testing.assert_allclose(np.diff(record.t_s), 0.0025, atol=1e-9)
    np.testing.assert_allclose(record.qpos[-1], env.robot.data.qpos, atol=1e-6)  # the fallen robot
    c = record.context
    assert (c.task, c.course, c.terrain_seed, c.reset_seed, c.put_backs, c.profile) == (
        "trail",
        "rock",
        FALL_SEED,
        0,
        0,
        "a1",
    )
    assert c.envelope["peak_torque_nm"] == 33.5 and c.catalogue_digest
    assert c.course_segments == ()  # a trail by name is rebuilt by its name
    assert set(info["failure"]) <= {
        "kind",
        "reason",
        "x_m",
        "t_s",
        "terrain",
        "cause",
        "y_m",
    }  # the dict as before
    assert np.isfinite(record.column("mpc_force_n")).all() and (record.column("ctrl_mode") == 3).all()
    assert (record.column("mpc_iterations") >= 0).all()  # DAQP reports its iterations


def test_recording_only_watches(fallen):
    from semloco.envs import make_terrain_env

    env, info = fallen
    other = make_terrain_env(trail=FALL_TRAIL, action_mode="speed", camera=False, terrain_seed=FALL_SEED)
    other.backend.recorder = None  # forensics off
    other.reset(seed=0)
    for _ in range(20):
        *_, terminated, _, other_info = other.step(np.array([FALL_SPEED_MPS, 0.0], np.float32))
        if terminated:
            break
    assert other_info["failure"] == info["failure"] and other.failure_records == [None]
    np.testing.assert_array_equal(other.robot.data.qpos, env.robot.data.qpos)  # bit for bit
    other.close()


def test_records_round_trip_compactly(fallen, tmp_path):
    env, _ = fallen
    record = env.last_failure_record()
    path = save_records(tmp_path / "r.failures.npz", [record, record])
    a, b = load_records(path)
    np.testing.assert_array_equal(a.state, record.state)
    np.testing.assert_array_equal(a.tick, record.tick)
    assert a.failure == record.failure and a.context == record.context and a.layout == record.layout
    assert b.column("leg_mode").shape == (800, 4)
    assert len(records_bytes([record])) < 250_000  # ~180 kB a failure
    assert load_records(records_bytes([])) == ()


def test_replay_finds_the_contacts_the_feet_sensed(fallen):
    from semloco.bench.replay import Replay

    env, _ = fallen
    record = env.last_failure_record()
    replay = Replay(record.context)
    try:
        assert not replay.world_changed
        tl = replay.timeline(record)
    finally:
        replay.close()
    # the controller read each tick's sensors a tick (the link's latency) before the tick began
    lag = 2
    true, sensed = tl.foot_force_n[:-lag], tl.sensed_force_n[lag:]
    up = tl.upright[lag:]
    threshold = record.context.contact_force_n
    assert ((true > threshold) == (sensed > threshold))[up].mean() > 0.9
    assert np.median(np.abs(true - sensed)[up]) < 6.0  # the sensors' offset and noise: 3 N and 2 N
    assert tl.trunk_contact[-1] or tl.tilt_deg[-1] > 60.0 or tl.height_m[-1] < 0.15  # it fell
    assert tl.terrain_names and set(tl.terrain_names) <= {"asphalt", "rock"}


def test_a_trail_given_as_a_spec_is_rebuilt_from_its_segments():
    from semloco.bench.replay import rebuild_env
    from semloco.bench.sweep import long_course
    from semloco.envs import make_terrain_env
    from semloco.envs.forensics import static_context

    course = long_course("rock", 5.0)  # the sweep's long course: a trail no name loads
    env = make_terrain_env(trail=course, camera=False, terrain_seed=2)
    try:
        context = RecordContext.from_json(json.loads(json.dumps(static_context(env).to_json())))
    finally:
        env.close()
    assert context.course == course.name and context.terrain_seed == 2
    assert context.course_segments == tuple((s.terrain, s.length_m, s.slope_deg) for s in course.segments)
    rebuilt = rebuild_env(context)
    try:
        assert rebuilt.task.trail.segments == course.segments
        assert rebuilt.world.terrain_at(course.segment_start(1) + 1.0, 0.0).name == "rock"
    finally:
        rebuilt.close()


# --- stored beside the runs, and explained ---------------------------------------------------------
def test_the_runner_stores_records_beside_a_run_and_drops_another_walks(tmp_path):
    key = {"format": "x"}
    path = tmp_path / "run-seed0.json"
    store(path, key, {"failures": 1}, {FAILURE_RECORDS_SUFFIX: b"npz"})
    assert (tmp_path / "run-seed0.failures.npz").read_bytes() == b"npz"
    assert json.loads(path.read_text())["files"] == {FAILURE_RECORDS_SUFFIX: "run-seed0.failures.npz"}
    assert load_stored(path, key) == {"failures": 1}
    store(path, key, {"failures": 0})  # walked again without a failure
    assert not (tmp_path / "run-seed0.failures.npz").exists() and "files" not in json.loads(path.read_text())


def _walked(spec):
    return Stored({"n": spec.n}, {FAILURE_RECORDS_SUFFIX: b"x" * spec.n})


def test_a_run_returning_its_own_files_keeps_them():
    stored = KeepRecords(_walked)(SimpleNamespace(n=2))
    assert stored == Stored({"n": 2}, {FAILURE_RECORDS_SUFFIX: b"xx"})
    assert KeepRecords(lambda spec: {"n": spec.n})(SimpleNamespace(n=1)) == {"n": 1}  # no record, no file


def _fails_twice(spec):
    """A run whose env keeps two failure records (a fake env: the recorder of a fake robot)."""
    robot = _fake_robot()
    env = SimpleNamespace(backend=SimpleNamespace(recorder=TickRecorder(robot, _fake_drag())))
    log = FailureRecords()
    log._context = RecordContext("trail", "rock", spec.n)
    for k in range(2):
        env.backend.recorder.tick(0.0025 * (k + 1), RobotState(), _fake_controller(), None)
        log.keep(Failure("fall", "trunk tipped over", float(k), t_s=0.0025 * (k + 1)), env)
    return {"failures": 2}


def test_the_runner_stores_the_records_its_runs_envs_kept(tmp_path):
    (result,) = run_all(_fails_twice, [SimpleNamespace(slug="walk", n=7)], run_dir=tmp_path)
    assert result == {"failures": 2}
    records = load_records(tmp_path / f"walk{FAILURE_RECORDS_SUFFIX}")
    assert [r.failure.x_m for r in records] == [0.0, 1.0] and [len(r) for r in records] == [1, 2]
    assert [r.context.put_backs for r in records] == [0, 1] and records[0].context.terrain_seed == 7


def test_bench_explain_writes_a_figure_and_a_cause_for_every_stored_failure(fallen, tmp_path):
    from semloco.cli import main

    env, _ = fallen
    record = env.last_failure_record()
    runs = tmp_path / "bench" / "runs"
    store(
        runs / "fixed-fast-rock-seed0.json",
        {"k": 1},
        {"failures": 1},
        {FAILURE_RECORDS_SUFFIX: records_bytes([record])},
    )
    save_records(runs / f"other-seed1{FAILURE_RECORDS_SUFFIX}", [record])
    assert main(["bench", "explain", str(tmp_path / "bench")]) == 0
    out = tmp_path / "bench" / "explain"
    summary = json.loads((out / "explain.json").read_text())
    assert len(summary["failures"]) == 2
    for item in summary["failures"]:
        assert item["cause"] in (*RULE_NAMES, UNEXPLAINED) and item["kind"] == "fall"
        assert (out / item["figure"]).stat().st_size > 10_000
        assert (out / item["figure"]).with_suffix(".svg").exists()
        assert all(h["rule"] in RULE_NAMES and h["before_failure_s"] >= 0 for h in item["hits"])
    assert {f["cause"] for f in summary["failures"]} == {
        summary["failures"][0]["cause"]
    }  # one record, one cause
    assert sum(sum(row.values()) for row in summary["counts"].values()) == 2
    assert "Root causes by terrain class" in (out / "explain.md").read_text()


def test_bench_explain_says_what_is_missing(tmp_path, capsys):
    from semloco.cli import main

    assert main(["bench", "explain", str(tmp_path)]) != 0
    assert "no failure records" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_explain_video_of_a_record(fallen, tmp_path):
    from semloco.bench.explain import explain_run_dir

    env, _ = fallen
    save_records(tmp_path / f"walk{FAILURE_RECORDS_SUFFIX}", [env.last_failure_record()])
    report = explain_run_dir(tmp_path, video=True)
    (item,) = report.failures
    assert item.video == "walk-0.mp4" and (tmp_path / "explain" / item.video).stat().st_size > 10_000


@pytest.mark.slow
def test_the_trail_benchmark_stores_its_failure_records_beside_its_runs(tmp_path):
    from semloco.bench.trail import run_trail_bench

    report = run_trail_bench(
        ["fixed-fast"], trail="rock", out=tmp_path, max_episode_s=12.0, steering="operator"
    )
    (run,) = report.runs
    stored = sorted((tmp_path / "runs").glob(f"*{FAILURE_RECORDS_SUFFIX}"))
    records = load_records(stored[0]) if stored else ()
    assert len(records) == run.failures >= 1
    assert [r.failure for r in records] == list(run.failure_log)
    assert [r.context.put_backs for r in records] == list(range(run.failures))
    files = json.loads(
        stored[0].with_name(stored[0].name.replace(FAILURE_RECORDS_SUFFIX, ".json")).read_text()
    )
    assert files["files"][FAILURE_RECORDS_SUFFIX] == stored[0].name


_XVFB = shutil.which("Xvfb")
_REQUIRE_DISPLAY = os.environ.get("SEMLOCO_REQUIRE_DISPLAY") == "1"


def _virtual_display():
    """tools/teleop_xvfb.py's Xvfb on a free display, and the environment that shows on it."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "tools" / "teleop_xvfb.py"
    spec = importlib.util.spec_from_file_location("teleop_xvfb", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.virtual_display(), module.display_env


def test_bench_explain_plays_a_record_in_the_viewer_on_a_virtual_display(fallen, tmp_path):
    import subprocess
    import sys

    if _XVFB is None:
        if _REQUIRE_DISPLAY:
            pytest.fail("SEMLOCO_REQUIRE_DISPLAY=1 but the Xvfb binary is missing (make setup-display)")
        pytest.skip("the viewer test needs the Xvfb binary (make setup-display)")
    env, _ = fallen
    save_records(tmp_path / f"walk{FAILURE_RECORDS_SUFFIX}", [env.last_failure_record()])
    display, display_env = _virtual_display()
    with display as name:
        run = subprocess.run(
            [sys.executable, "-m", "semloco.cli", "bench", "explain", str(tmp_path), "--viewer", "--json"],
            env=display_env(name), capture_output=True, text=True, timeout=300,
        )  # fmt: skip
    assert run.returncode == 0, run.stderr
    (item,) = json.loads(run.stdout)["failures"]
    assert item["viewer_frames"] >= 800 // 7 - 1  # the whole record, ~60 frames a second
    assert (tmp_path / "explain" / item["figure"]).exists()
