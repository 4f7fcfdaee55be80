"""The A1 joint motor model: torque–speed envelope, friction, wire-quantised gains."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from semloco.control import ControllerConfig, GaitSelector, stand_up_on
from semloco.robot import MotorCommand, MujocoRobot, MujocoRobotConfig, a1, load_robot_spec
from semloco.robot.actuator import ACTUATOR_PRESETS, ActuatorModel, TorqueEnvelope
from semloco.robot.udp.wire import decode_command, encode_command
from semloco.sim.scene import WalkSceneSpec, build_walk_scene

A1 = ACTUATOR_PRESETS["a1"]
IDEAL = ACTUATOR_PRESETS["ideal"]


def test_envelope_halves_the_motion_aligned_torque_midway_between_corner_and_no_load_speed():
    mid = 0.5 * (A1.corner_speed_radps + A1.no_load_speed_radps)
    dq = np.array([mid, -mid, mid, -mid])
    tau = np.array([33.5, -33.5, -33.5, 33.5])  # aligned, aligned, braking, braking
    out = A1.delivered_torque(tau, dq)
    np.testing.assert_allclose(out[:2], [A1.peak_torque_nm / 2, -A1.peak_torque_nm / 2], atol=1e-9)
    np.testing.assert_allclose(out[2:], [-A1.braking_torque_nm, A1.braking_torque_nm])


def test_envelope_holds_peak_torque_below_the_corner_and_none_beyond_no_load_speed():
    dq = np.array([0.9 * A1.corner_speed_radps, 1.1 * A1.no_load_speed_radps, -1.1 * A1.no_load_speed_radps])
    out = A1.delivered_torque(np.array([40.0, 10.0, 10.0]), dq)
    np.testing.assert_allclose(out, [A1.peak_torque_nm, 0.0, 10.0])


def test_a_command_within_the_peak_passes_unchanged_at_rest():
    tau = np.linspace(-33.5, 33.5, 12)
    np.testing.assert_array_equal(A1.delivered_torque(tau, np.zeros(12)), tau)


def test_ideal_preset_is_a_plain_symmetric_clip():
    rng = np.random.default_rng(3)
    tau, dq = rng.normal(0, 40, 12), rng.normal(0, 30, 12)
    former = np.minimum(np.maximum(tau, -a1.TORQUE_LIMIT_NM), a1.TORQUE_LIMIT_NM)
    out = np.empty(12)
    TorqueEnvelope(IDEAL)(tau.copy(), dq, out)
    np.testing.assert_array_equal(out, former)
    assert IDEAL.coulomb_friction_nm is None and IDEAL.viscous_friction_nms is None
    assert not IDEAL.wire_quantized


def test_isaac_lab_dc_motor_is_the_zero_corner_case():
    dc = ActuatorModel(corner_speed_radps=0.0, no_load_speed_radps=21.0)
    speeds = np.array([0.0, 7.0, 14.0, 21.0])
    np.testing.assert_allclose(dc.aligned_limit_nm(speeds), 33.5 * (1 - speeds / 21.0))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"peak_torque_nm": -1.0}, "peak_torque_nm"),
        ({"braking_torque_nm": 0.0}, "braking_torque_nm"),
        ({"corner_speed_radps": 21.0, "no_load_speed_radps": 21.0}, "no_load_speed_radps"),
        ({"corner_speed_radps": 10.0, "no_load_speed_radps": 5.0}, "no_load_speed_radps"),
        ({"corner_speed_radps": -1.0}, "corner_speed_radps"),
        ({"coulomb_friction_nm": -0.1}, "coulomb_friction_nm"),
        ({"viscous_friction_nms": math.nan}, "viscous_friction_nms"),
    ],
)
def test_invalid_actuator_raises_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ActuatorModel(**kwargs)


def test_wire_quantisation_matches_the_udp_codec_and_is_idempotent():
    rng = np.random.default_rng(1)
    cmd = MotorCommand(
        q_des=rng.normal(0, 1, 12),
        dq_des=rng.normal(0, 5, 12),
        kp=rng.uniform(0, 100, 12),
        kd=rng.uniform(0, 5, 12),
        tau_ff=rng.uniform(-30, 30, 12),
    )
    once = A1.quantize_command(cmd.q_des, cmd.dq_des, cmd.kp, cmd.kd, cmd.tau_ff)
    sent = decode_command(encode_command(cmd))
    for got, wire in zip(once, (sent.q, sent.dq, sent.kp, sent.kd, sent.tau), strict=True):
        np.testing.assert_array_equal(got, wire[: a1.NUM_JOINTS])
    twice = A1.quantize_command(*once)
    for a, b in zip(once, twice, strict=True):
        np.testing.assert_array_equal(a, b)


def _floating_robot(actuator):
    model = build_walk_scene(WalkSceneSpec())
    model.opt.gravity[:] = 0.0  # the legs swing freely, nothing but the motors acts
    robot = MujocoRobot(model, MujocoRobotConfig(actuator=actuator, profile="ideal"))
    robot.reset(base_pos_m=(0.0, 0.0, 1.0))
    return robot


NO_ENVELOPE = ActuatorModel(corner_speed_radps=math.inf, no_load_speed_radps=math.inf)


@pytest.mark.parametrize(("actuator", "envelope"), [(A1, True), (NO_ENVELOPE, False)])
def test_a_calf_driven_hard_stays_near_the_no_load_speed_only_with_the_envelope(actuator, envelope):
    robot = _floating_robot(actuator)
    q = a1.STAND_POSE_RAD.copy()
    q[2::3] = a1.JOINT_LOWER_RAD[2] + 0.05  # calves folded: room to extend
    robot.reset(joint_pos_rad=q, base_pos_m=(0.0, 0.0, 1.0))
    calf = np.arange(12) % 3 == 2
    # hips and thighs held, calves at full torque towards extension
    cmd = MotorCommand(
        q_des=q, kp=np.where(calf, 0.0, 60.0), kd=np.where(calf, 0.0, 2.0), tau_ff=np.where(calf, 33.5, 0.0)
    )
    peak = 0.0
    for _ in range(32):  # 80 ms: the calf covers most of its range
        robot.apply(cmd)
        peak = max(peak, float(np.abs(robot.read_state().dq[calf]).max()))
    if envelope:
        assert 0.9 * A1.no_load_speed_radps <= peak <= 1.05 * A1.no_load_speed_radps
    else:
        assert peak > 1.3 * A1.no_load_speed_radps


def test_a1_actuator_sets_joint_friction_and_ideal_keeps_the_mjcf():
    ideal = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(profile="ideal"))
    real = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(actuator=A1, profile="ideal"))
    plain = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(profile="ideal"))
    v = plain._vadr
    np.testing.assert_array_equal(ideal.model.dof_damping[v], plain.model.dof_damping[v])
    np.testing.assert_array_equal(ideal.model.dof_frictionloss[v], plain.model.dof_frictionloss[v])
    np.testing.assert_array_equal(real.model.dof_damping[v], np.full(12, A1.viscous_friction_nms))
    np.testing.assert_array_equal(real.model.dof_frictionloss[v], np.full(12, A1.coulomb_friction_nm))


def _weak_motor_model(tmp_path, limit_nm: float = 20.0) -> Path:
    """The shipped A1 with every actuator's ctrlrange at ±``limit_nm``, as an MJCF file."""
    spec = load_robot_spec()
    for actuator in spec.actuators:
        actuator.ctrlrange = [-limit_nm, limit_nm]
    path = tmp_path / "a1_weak_motors.xml"
    path.write_text(spec.to_xml())
    return path


@pytest.mark.parametrize("profile", ["a1", "ideal"])
def test_motors_weaker_than_the_profile_deliver_at_most_the_models_ctrlrange(tmp_path, profile):
    model = build_walk_scene(WalkSceneSpec(model_path=_weak_motor_model(tmp_path)))
    model.opt.gravity[:] = 0.0
    with pytest.warns(UserWarning, match=r"ctrlrange allows ±20 Nm, below the motor model's 33.5 Nm"):
        robot = MujocoRobot(model, MujocoRobotConfig(profile=profile))
    assert robot.torque_limit_nm == 20.0
    robot.reset(base_pos_m=(0.0, 0.0, 1.0))
    signs = np.where(np.arange(12) % 2 == 0, 1.0, -1.0)
    for _ in range(20):
        robot.apply(MotorCommand(tau_ff=33.5 * signs))
        delivered = robot.data.ctrl[robot._act]
        assert np.abs(delivered).max() <= 20.0
    assert np.abs(delivered).max() == 20.0  # at rest the cap, not the envelope, binds


def test_a_walk_on_weaker_motors_never_applies_more_than_their_ctrlrange(tmp_path, controller_factory):
    path = _weak_motor_model(tmp_path)
    with pytest.warns(UserWarning, match="ctrlrange"):
        robot = MujocoRobot(build_walk_scene(WalkSceneSpec(model_path=path)), MujocoRobotConfig())
    robot.reset(base_pos_m=(0.0, 0.0, a1.PLACE_HEIGHT_M))
    largest = [0.0]

    def record(model, data):  # before each substep: the torque of the one before
        largest[0] = max(largest[0], float(np.abs(data.ctrl[robot._act]).max()))

    robot.before_substep.append(record)
    controller = controller_factory(
        ControllerConfig(joint_damping_nms=robot.joint_damping_nms), model_path=path
    )
    stand_up_on(robot, controller, stand_up_s=0.5, settle_s=0.25)
    skill = GaitSelector().skill(1.0)
    for _ in range(200):
        robot.apply(controller.step(robot.read_state(), skill))
    assert 15.0 < largest[0] <= 20.0


def test_the_shipped_model_leaves_the_profiles_torque_limit_as_it_is():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig())
    assert robot.torque_limit_nm == a1.TORQUE_LIMIT_NM == A1.peak_torque_nm


def test_a_braking_torque_beyond_the_models_ctrlrange_is_capped_there():
    with pytest.warns(UserWarning, match="±33.5 Nm, below the motor model's 40 Nm"):
        robot = MujocoRobot(
            build_walk_scene(WalkSceneSpec()),
            MujocoRobotConfig(actuator=ActuatorModel(braking_torque_nm=40.0)),
        )
    assert robot.torque_limit_nm == 33.5


def test_tau_est_reports_the_delivered_torque_at_speed():
    robot = _floating_robot(A1)
    robot.data.qvel[robot._vadr] = 15.0  # every joint moving at 15 rad/s
    mujoco.mj_forward(robot.model, robot.data)
    robot.apply(MotorCommand(tau_ff=np.full(12, 33.5)))
    state = robot.read_state()
    np.testing.assert_array_equal(state.tau_est, robot.data.ctrl[robot._act])
    assert (state.tau_est < 28.0).all()  # the envelope at ≥ 12 rad/s allows < 26 Nm
