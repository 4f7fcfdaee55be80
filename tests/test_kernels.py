"""The compiled kernels (`semloco.jit`): the same numbers as the formulas they replace, and
clear errors where a user array of the wrong shape would otherwise be read out of bounds."""

import numpy as np
import pytest

from semloco.control import A1Kinematics, VelocityEstimator, fit_ground_normal, swing_point
from semloco.control.controller import LocomotionController
from semloco.control.kinematics import legs_ik
from semloco.jit import as_array
from semloco.resources import a1_model_path
from semloco.robot import MotorCommand, MujocoRobot, MujocoRobotConfig, RobotState, UnsafeCommandError, a1
from semloco.robot.actuator import ACTUATOR_PRESETS, TorqueEnvelope
from semloco.robot.safety import SafetyLimits, clamp_command
from semloco.sim.scene import WalkSceneSpec, build_walk_scene


@pytest.fixture(scope="module")
def kin():
    return A1Kinematics()


def test_closed_form_foot_jacobians_equal_pinocchios(kin):
    rng = np.random.default_rng(4)
    for _ in range(50):
        q = a1.STAND_POSE_RAD + rng.uniform(-0.6, 0.6, 12)
        feet, jac = kin.update(q)
        feet_ref, jac6_ref = kin.pinocchio_update(q)
        np.testing.assert_allclose(feet, feet_ref, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(kin.foot_jacobians6, jac6_ref, rtol=0.0, atol=1e-12)
        np.testing.assert_array_equal(jac, kin.foot_jacobians6[:, :3, :])


def test_a_model_whose_feet_sit_off_the_calf_axis_is_refused(tmp_path):
    text = a1_model_path().read_text()
    moved = text.replace('<body name="FR_foot" pos="0 0 -0.2">', '<body name="FR_foot" pos="0.03 0 -0.2">')
    assert moved != text
    path = tmp_path / "a1_bent_calf.xml"
    path.write_text(moved)
    with pytest.raises(ValueError, match="not an A1-like chain"):
        A1Kinematics(path)


def test_motor_law_kernel_gives_the_envelope_of_the_pd_torque():
    envelope = TorqueEnvelope(ACTUATOR_PRESETS["a1"])
    rng = np.random.default_rng(5)
    for _ in range(20):
        q_des, dq_des, q, dq = (rng.normal(0.0, s, 12) for s in (1.0, 5.0, 1.0, 25.0))
        kp, kd, tau_ff = rng.uniform(0, 200, 12), rng.uniform(0, 10, 12), rng.normal(0, 20, 12)
        out = np.empty(12)
        envelope.motor_torque(np.stack([q_des, dq_des, kp, kd, tau_ff]), q, dq, out)
        tau = kp * (q_des - q) + kd * (dq_des - dq) + tau_ff
        np.testing.assert_array_equal(out, ACTUATOR_PRESETS["a1"].delivered_torque(tau, dq))
        assert np.all(np.abs(out) <= ACTUATOR_PRESETS["a1"].braking_torque_nm)


def test_a_command_of_the_wrong_shape_is_refused_by_name():
    cmd = MotorCommand(kp=np.full(3, 10.0))
    with pytest.raises(UnsafeCommandError, match=r"shape \(12,\).*'kp': \(3,\)"):
        clamp_command(cmd, SafetyLimits())


def test_a_state_of_the_wrong_shape_is_refused_before_any_kernel_reads_it():
    controller = LocomotionController()
    state = RobotState(q=a1.STAND_POSE_RAD.copy(), foot_force_n=np.zeros(2))
    with pytest.raises(ValueError, match="foot_force_n"):
        controller.step(state, None)


def test_public_helpers_check_the_shapes_they_hand_to_kernels(kin):
    with pytest.raises(ValueError, match=r"up must have shape \(3,\)"):
        swing_point(np.zeros(3), np.zeros(3), 0.1, np.zeros(2), 0.5, 0.2, np.zeros(3))
    with pytest.raises(ValueError, match="foot_pos must have shape"):
        legs_ik(kin.stacked_legs, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="contact_pos_base"):
        fit_ground_normal(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="foot_vel_base"):
        VelocityEstimator().update(
            0.0025, np.eye(3), np.zeros(3), np.zeros(3), np.zeros((4, 3)), np.zeros((3, 3)), np.ones(4)
        )
    assert as_array("x", [1, 2, 3], (None,)).dtype == np.float64


def test_privileged_contacts_name_the_ground_under_each_foot_and_see_a_lying_trunk():
    robot = MujocoRobot(build_walk_scene(WalkSceneSpec()), MujocoRobotConfig(profile="ideal"))
    truth = robot.privileged_state()
    assert not truth.trunk_ground_contact
    for _ in range(800):  # limp: the robot folds onto the floor
        robot.apply(MotorCommand.damping(kd=0.5))
    truth = robot.privileged_state()
    assert truth.trunk_ground_contact
    assert set(truth.foot_ground_geoms) <= {"floor", ""}
