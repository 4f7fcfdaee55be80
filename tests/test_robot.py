import dataclasses
import inspect
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from semloco.control import ControllerConfig
from semloco.control.geometry import quat_to_matrix, yaw_of
from semloco.resources import a1_model_path
from semloco.robot import (
    MotorCommand,
    MujocoRobot,
    MujocoRobotConfig,
    RobotModelError,
    RobotState,
    SafetyLimits,
    SensorNoise,
    UnsafeCommandError,
    a1,
    clamp_command,
    load_robot_spec,
    quat_yaw_rad,
)
from semloco.robot.types import PROPRIO_DIM, PROPRIO_FIELDS, PROPRIO_SLICES
from semloco.robot.udp.client import A1UdpRobot
from semloco.sim.scene import WalkSceneSpec, build_walk_scene


def test_safety_clamp_limits_positions_torques_and_gains():
    limits = SafetyLimits()
    cmd = MotorCommand(
        q_des=np.full(12, 5.0),
        dq_des=np.zeros(12),
        kp=np.full(12, 50.0),
        kd=np.full(12, 1.0),
        tau_ff=np.full(12, 100.0),
    )
    cmd.kp[0] = 0.0  # a joint without position loop keeps its (ignored) q_des
    cmd.q_des[1] = a1.POS_STOP_F
    out = clamp_command(cmd, limits)
    assert out.q_des[0] == 5.0 and out.q_des[1] == a1.POS_STOP_F
    np.testing.assert_allclose(out.q_des[2:], np.minimum(5.0, a1.JOINT_UPPER_RAD[2:]))
    np.testing.assert_allclose(out.tau_ff, a1.TORQUE_LIMIT_NM)
    big = dataclasses.replace(cmd, kp=np.full(12, 1e4))
    assert clamp_command(big, limits).kp.max() == limits.kp_max


@pytest.mark.parametrize("field", ["q_des", "dq_des", "kp", "kd", "tau_ff"])
def test_safety_clamp_rejects_non_finite_commands_by_field(field):
    cmd = MotorCommand.damping()
    getattr(cmd, field)[3] = np.nan
    with pytest.raises(UnsafeCommandError, match=field):
        clamp_command(cmd, SafetyLimits())


def test_motor_law_is_applied_and_clipped_at_every_physics_step(flat_robot):
    robot = flat_robot
    q0 = robot.read_state().q
    cmd = MotorCommand(
        q_des=q0 + 0.1, dq_des=np.zeros(12), kp=np.full(12, 20.0), kd=np.zeros(12), tau_ff=np.zeros(12)
    )
    cmd.tau_ff[0] = 100.0  # far past the motor limit
    robot.apply(cmd)
    s = robot.read_state()
    # the torque of the last substep, computed from the state before that substep
    assert s.tau_est[0] == pytest.approx(a1.TORQUE_LIMIT_NM)
    assert np.all(np.abs(s.tau_est) <= a1.TORQUE_LIMIT_NM + 1e-12)
    assert 0.0 < s.tau_est[4] <= 20.0 * 0.1 + 1e-9


def test_state_reports_only_what_the_a1_measures(flat_robot):
    fields = {f.name for f in dataclasses.fields(RobotState)}
    assert fields == {"t_s", "q", "dq", "tau_est", "quat_wxyz", "gyro_radps", "acc_mps2", "foot_force_n"}
    truth = flat_robot.privileged_state()
    assert truth.base_pos_m.shape == (3,) and len(truth.foot_ground_geoms) == 4


def test_standing_robot_feels_its_weight_on_the_feet(flat_robot):
    robot = flat_robot
    hold = MotorCommand(
        q_des=a1.STAND_POSE_RAD.copy(),
        dq_des=np.zeros(12),
        kp=np.full(12, 100.0),
        kd=np.full(12, 3.0),
        tau_ff=np.zeros(12),
    )
    for _ in range(400):
        robot.apply(hold)
    s = robot.read_state()
    assert s.foot_force_n.sum() == pytest.approx(robot.model.body_mass.sum() * 9.81, rel=0.05)
    assert s.acc_mps2[2] == pytest.approx(9.81, abs=0.3)
    assert robot.privileged_state().foot_ground_geoms == ("floor",) * 4


def test_latency_delays_the_reported_state():
    model = build_walk_scene(WalkSceneSpec())
    late = MujocoRobot(model, MujocoRobotConfig(latency_s=0.005, profile="ideal"))
    now = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(profile="ideal"))
    cmd = MotorCommand.damping(kd=0.0)
    for _ in range(8):
        late.apply(cmd)
        now.apply(cmd)
    assert late.read_state().t_s == pytest.approx(now.read_state().t_s - 0.005)
    hist = [now.read_state()]
    for _ in range(2):
        now.apply(cmd)
        hist.append(now.read_state())
    for _ in range(2):
        late.apply(cmd)
    np.testing.assert_allclose(late.read_state().q, hist[0].q, atol=1e-12)


def test_noise_is_seeded():
    a = MujocoRobot(
        build_walk_scene(WalkSceneSpec()),
        MujocoRobotConfig(noise=SensorNoise(q_rad=0.01), profile="ideal"),
        rng=np.random.default_rng(5),
    )
    b = MujocoRobot(
        build_walk_scene(WalkSceneSpec()),
        MujocoRobotConfig(noise=SensorNoise(q_rad=0.01), profile="ideal"),
        rng=np.random.default_rng(5),
    )
    np.testing.assert_array_equal(a.read_state().q, b.read_state().q)
    assert not np.array_equal(a.read_state().q, a.read_state().q)  # fresh noise per reading


def test_physics_step_must_divide_the_control_tick():
    with pytest.raises(ValueError, match="divide"):
        MujocoRobotConfig(sim_dt_s=0.001)
    with pytest.raises(ValueError, match="latency"):
        MujocoRobotConfig(latency_s=0.0003)


def test_model_missing_a_joint_is_reported_by_name(tmp_path: Path):
    text = a1_model_path().read_text().replace('name="RL_calf_joint"', 'name="RL_knee"')
    text = text.replace('joint="RL_calf_joint"', 'joint="RL_knee"')
    bad = tmp_path / "a1_renamed.xml"
    bad.write_text(text)
    with pytest.raises(RobotModelError, match="RL_calf_joint"):
        load_robot_spec(bad)


def test_missing_model_file_is_a_clear_error(tmp_path: Path):
    with pytest.raises(RobotModelError, match="not found"):
        load_robot_spec(tmp_path / "nope.xml")


def test_scene_options_build_ramp_and_payload():
    model = build_walk_scene(WalkSceneSpec(slope_deg=10.0, payload_kg=2.0, friction=0.5))
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) for i in range(model.ngeom)}
    assert {"floor", "ramp_up", "ramp_top", "ramp_down"} <= names
    assert model.body_mass.sum() == pytest.approx(12.453 + 2.0)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert model.geom_friction[floor, 0] == 0.5
    with pytest.raises(ValueError, match="slope_deg"):
        WalkSceneSpec(slope_deg=float("nan"))


def test_model_loading_and_ground_priority_live_in_the_robot_layer_and_scene_keeps_them():
    from semloco.robot import model_check
    from semloco.sim import scene

    assert scene.load_robot_spec is model_check.load_robot_spec
    assert scene.GROUND_PRIORITY == a1.GROUND_PRIORITY


def test_shipped_feet_have_the_foot_priority_below_the_grounds():
    model = load_robot_spec().compile()
    geom = mujoco.mjtObj.mjOBJ_GEOM
    feet = [mujoco.mj_name2id(model, geom, f"{leg}_foot_collision") for leg in a1.LEG_NAMES]
    assert min(feet) >= 0
    assert [int(model.geom_priority[g]) for g in feet] == [a1.FOOT_PRIORITY] * a1.NUM_LEGS
    assert a1.GROUND_PRIORITY > a1.FOOT_PRIORITY


def _yaw_formula(q_wxyz) -> float:
    w, x, y, z = (float(v) for v in q_wxyz)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def test_quat_yaw_is_the_formula_bit_for_bit_on_float64_float32_and_tuples():
    rng = np.random.default_rng(7)
    quats = rng.normal(size=(500, 4))
    quats[:250] /= np.linalg.norm(quats[:250], axis=1, keepdims=True)
    for q in quats:
        assert quat_yaw_rad(q) == _yaw_formula(q)
        assert quat_yaw_rad(q.astype(np.float32)) == _yaw_formula(q.astype(np.float32))
        assert quat_yaw_rad(tuple(q.tolist())) == _yaw_formula(q)
    turn = 0.7
    assert quat_yaw_rad(np.array([math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2)])) == pytest.approx(turn)


def test_the_controllers_heading_of_a_matrix_is_the_yaw_of_its_unit_quaternion():
    rng = np.random.default_rng(8)
    for q in rng.normal(size=(200, 4)):
        norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        assert yaw_of(quat_to_matrix(q)) == quat_yaw_rad(q / norm)


def test_proprio_layout_follows_the_robot_state_fields():
    assert PROPRIO_DIM == 38
    assert PROPRIO_SLICES["quat_wxyz"] == slice(24, 28)
    state = RobotState()
    assert sum(getattr(state, name).size for name in PROPRIO_FIELDS) == PROPRIO_DIM
    assert set(PROPRIO_FIELDS) == {f.name for f in dataclasses.fields(RobotState)} - {"t_s", "tau_est"}


def test_robot_controller_and_udp_link_default_to_the_a1_control_period():
    udp_default = inspect.signature(A1UdpRobot).parameters["control_dt_s"].default
    defaults = (MujocoRobotConfig().control_dt_s, ControllerConfig().control_dt_s, udp_default)
    assert defaults == (a1.CONTROL_DT_S,) * 3
    assert a1.STAND_HEIGHT_M < a1.PLACE_HEIGHT_M
