"""Robot profiles: "a1" (the default, the real one's motors and sensors) and "ideal"."""

import numpy as np
import pytest

from semloco.bench.trail import TrailRun, run_one
from semloco.cli import main
from semloco.envs import make_terrain_env
from semloco.robot import MotorCommand, MujocoRobot, MujocoRobotConfig, robot_profile
from semloco.robot.actuator import ACTUATOR_PRESETS
from semloco.robot.sensing import SENSOR_PRESETS
from semloco.sim.scene import WalkSceneSpec, build_walk_scene


def _stand_and_read(config: MujocoRobotConfig, ticks: int = 40):
    robot = MujocoRobot(build_walk_scene(WalkSceneSpec()), config, rng=np.random.default_rng(3))
    robot.reset()
    states = [robot.read_state()]
    for _ in range(ticks):
        robot.apply(MotorCommand.damping())
        states.append(robot.read_state())
    return robot, states


def test_the_default_robot_is_the_realistic_a1():
    config = MujocoRobotConfig()
    assert config.profile_name == "a1"
    assert config.actuator_model == ACTUATOR_PRESETS["a1"]
    assert config.sensor_profile is not None and config.sensor_profile.yaw_drift_radps > 0
    assert config.latency_steps == round(SENSOR_PRESETS["a1"].state_latency_s / config.sim_dt_s) > 0


def test_ideal_profile_reports_the_exact_simulator_state():
    robot, states = _stand_and_read(MujocoRobotConfig(profile="ideal"))
    np.testing.assert_array_equal(states[-1].q, robot.data.qpos[robot._qadr])


def test_a1_profile_reports_quantised_noisy_delayed_joint_angles():
    robot, states = _stand_and_read(MujocoRobotConfig(profile="a1"))
    q_true = robot.data.qpos[robot._qadr]
    assert not np.array_equal(states[-1].q, q_true)
    assert np.abs(states[-1].q - q_true).max() < 0.01  # noise and a few ms of lag, not a wrong pose


def test_explicit_actuator_and_sensing_replace_the_profiles():
    config = MujocoRobotConfig(
        profile="a1", actuator=ACTUATOR_PRESETS["ideal"], sensing=SENSOR_PRESETS["ideal"]
    )
    assert config.sensor_profile is None and config.actuator_model == ACTUATOR_PRESETS["ideal"]
    _, sa = _stand_and_read(config)
    _, sb = _stand_and_read(MujocoRobotConfig(profile="ideal"))
    np.testing.assert_array_equal(sa[-1].q, sb[-1].q)


def test_unknown_profile_is_rejected_by_name():
    with pytest.raises(ValueError, match=r"unknown robot profile 'a2'.*a1, ideal"):
        MujocoRobotConfig(profile="a2")
    with pytest.raises(ValueError, match="unknown robot profile"):
        make_terrain_env(trail="mixed_short", camera=False, profile="a2")
    assert robot_profile("ideal").name == "ideal"


def test_env_builds_its_robot_with_the_profile_it_is_given():
    for name in ("a1", "ideal"):
        env = make_terrain_env(trail="mixed_short", camera=False, profile=name)
        try:
            assert env.robot.config.profile_name == name
            # the controller cancels the damping this robot's joints really have
            np.testing.assert_allclose(env.controller.config.joint_damping_nms, env.robot.joint_damping_nms)
        finally:
            env.close()


def test_env_rejects_a_profile_that_contradicts_its_robot_config():
    with pytest.raises(ValueError, match="differs from robot_config's profile"):
        make_terrain_env(trail="mixed_short", camera=False, profile="ideal", robot_config=MujocoRobotConfig())


def test_stored_trail_runs_are_keyed_and_named_by_profile():
    a1 = TrailRun("fixed-slow", "mixed_short", 0)
    ideal = TrailRun("fixed-slow", "mixed_short", 0, profile="ideal")
    assert a1.profile == "a1" and a1 != ideal and a1.slug != ideal.slug


def test_a_trail_run_records_the_profile_it_walked():
    result = run_one(TrailRun("fixed-slow", "mixed_short", 0, profile="ideal"), max_episode_s=2.0)
    assert result.profile == "ideal"
    assert result.to_json()["profile"] == "ideal"


def test_cli_rejects_an_unknown_profile_before_any_work(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["walk", "--profile", "a2"])
    assert exit_.value.code == 2
    assert "--profile" in capsys.readouterr().err
