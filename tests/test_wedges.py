import mujoco
import numpy as np
import pytest

from semloco.bench.wedges import WedgeDetector, run_wedge_bench
from semloco.cli import main
from semloco.robot import a1
from semloco.sim.scene import WalkSceneSpec, build_walk_scene


def feed(detector, model, data, forces_n):
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in a1.FOOT_FORCE_SENSORS]
    for force in forces_n:
        data.sensordata[model.sensor_adr[ids]] = force
        detector(model, data)


def test_a_foot_held_above_the_force_counts_once_and_a_touchdown_spike_not_at_all():
    model = build_walk_scene(WalkSceneSpec())
    data = mujoco.MjData(model)
    det = WedgeDetector(model, sim_dt_s=0.0005, force_n=400.0, hold_s=0.05)  # 100 substeps
    spike = [np.array([900.0, 60, 60, 0])] * 20 + [np.array([60.0, 60, 60, 0])] * 5
    feed(det, model, data, spike)
    assert det.wedges == 0
    held = [np.array([60.0, 1600, 60, 0])] * 300  # one foot trapped for 150 ms
    feed(det, model, data, held)
    assert det.wedges == 1
    assert det.peak_force_n == pytest.approx(1600.0)


def test_wedge_bench_refuses_an_unknown_trail_and_bad_speeds_before_walking(tmp_path):
    with pytest.raises(ValueError, match="unknown trail"):
        run_wedge_bench("no_such_trail", [0.9], out=tmp_path)
    with pytest.raises(ValueError, match="speed"):
        run_wedge_bench("course_gravel", [3.0])
    with pytest.raises(ValueError, match="foot_contact"):
        run_wedge_bench("course_gravel", [0.9], out=tmp_path, foot_contact="mesh")
    with pytest.raises(ValueError, match="cannot read terrain catalogue"):
        run_wedge_bench("course_gravel", [0.9], out=tmp_path, catalogue_path=str(tmp_path / "none.toml"))
    assert not (tmp_path / "runs").exists()


def test_a_wedge_run_on_the_continuous_surface_is_stored_apart_from_one_on_the_height_field():
    from semloco.bench.wedges import WedgeRun

    prisms = WedgeRun("course_gravel", 0.95, 0, foot_contact="hfield")
    plates = WedgeRun("course_gravel", 0.95, 0, foot_contact="surface")
    assert prisms.slug != plates.slug and "surface" in plates.slug


def test_a_wedge_run_on_another_catalogue_is_keyed_by_that_catalogues_physics(tmp_path):
    from semloco.bench.runner import physics_digest
    from semloco.resources import data_path

    text = (data_path("envs") / "terrains.toml").read_text()
    other = tmp_path / "terrains.toml"
    other.write_text(text.replace("cobble_height_m = 0.1", "cobble_height_m = 0.08", 1))
    assert physics_digest("course_gravel", str(other)) != physics_digest("course_gravel")
    # what the feet stand on is part of a trail's physics
    assert physics_digest("course_gravel", foot_contact="hfield") != physics_digest(
        "course_gravel", foot_contact="surface"
    )
    assert physics_digest("course_gravel", str(data_path("envs") / "terrains.toml")) == physics_digest(
        "course_gravel"
    )


def test_bench_wedges_cli_rejects_zero_seeds(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "wedges", "--seeds", "0"])
    assert exc.value.code == 2


def test_wedge_bench_walks_the_course_and_resumes_from_its_stored_runs(tmp_path):
    report = run_wedge_bench("course_gravel", [0.95], seeds=1, out=tmp_path)
    (run,) = report.runs
    assert run.distance_m > 9.0 and run.failures == len(run.failure_log)  # failures recovered
    assert report.summary[0].wedges == run.wedges and report.summary[0].failures == run.failures
    assert (tmp_path / "wedges.json").is_file() and (tmp_path / "wedges.md").is_file()
    again = run_wedge_bench("course_gravel", [0.95], seeds=1, out=tmp_path)
    assert again.runs == report.runs  # wall_s too: the stored run, not a new walk
