import math

import numpy as np
import pytest

from semloco.control import ControllerMode, GaitSelector, LocomotionController
from semloco.robot import MujocoRobot, RobotState, a1
from semloco.sim.scene import WalkSceneSpec, build_walk_scene
from semloco.sim.walk import WalkConfig, fell, run_walk


def test_standing_balance_holds_height_for_5s(flat_robot):
    robot = flat_robot
    ctrl = LocomotionController()
    ctrl.reset(robot.reset(), standing=True)
    heights = []
    for _ in range(round(5.0 / robot.control_dt_s)):
        robot.apply(ctrl.step(robot.read_state(), None))
        heights.append(robot.privileged_state().base_pos_m[2])
    assert not fell(robot)
    assert ctrl.mode is ControllerMode.STAND
    assert np.mean(heights[-400:]) == pytest.approx(ctrl.stand_height_m, abs=0.015)
    assert np.ptp(heights[-400:]) < 0.005
    truth = robot.privileged_state()
    assert np.linalg.norm(truth.base_lin_vel_world_mps) < 0.02


def test_stand_up_from_lying_then_sit_down_ends_in_damping():
    robot = MujocoRobot(build_walk_scene(WalkSceneSpec()))
    state = robot.reset(joint_pos_rad=a1.LIE_POSE_RAD, base_pos_m=(0.0, 0.0, 0.14))
    ctrl = LocomotionController()
    ctrl.reset(state, standing=False)
    for _ in range(200):  # settle limp
        robot.apply(ctrl.step(robot.read_state()))
    ctrl.stand_up(robot.read_state().q, duration_s=1.0)
    for _ in range(round(2.0 / robot.control_dt_s)):
        robot.apply(ctrl.step(robot.read_state()))
    assert ctrl.mode is ControllerMode.STAND
    assert robot.privileged_state().base_pos_m[2] == pytest.approx(0.27, abs=0.02)
    ctrl.sit_down(robot.read_state().q, duration_s=1.0)
    for _ in range(round(1.5 / robot.control_dt_s)):
        cmd = ctrl.step(robot.read_state())
        robot.apply(cmd)
    assert ctrl.mode is ControllerMode.DAMPING
    assert np.all(cmd.kp == 0) and np.all(cmd.tau_ff == 0)
    assert robot.privileged_state().base_pos_m[2] < 0.16


def test_trot_tracks_1mps_on_flat_for_10s():
    r = run_walk(WalkConfig(speed_mps=1.0, duration_s=10.0))
    assert r.falls == 0
    assert r.mean_speed_mps == pytest.approx(1.0, rel=0.10)
    assert r.lateral_drift_m < 0.5
    assert r.mpc_failures == 0


def test_controller_rejects_non_finite_state_and_wrong_skill_type(flat_robot):
    ctrl = LocomotionController()
    state = flat_robot.read_state()
    ctrl.reset(state, standing=True)
    bad = RobotState(**{**state.__dict__, "gyro_radps": np.array([0.0, math.nan, 0.0])})
    with pytest.raises(ValueError, match="gyro_radps"):
        ctrl.step(bad, None)
    with pytest.raises(TypeError, match="Skill"):
        ctrl.step(state, 1.0)


def test_walk_command_is_finite_and_within_limits(flat_robot):
    robot = flat_robot
    ctrl = LocomotionController()
    ctrl.reset(robot.reset(), standing=True)
    skill = GaitSelector().skill(1.5, 0.3)
    for _ in range(400):
        cmd = ctrl.step(robot.read_state(), skill)
        for name in ("q_des", "dq_des", "kp", "kd", "tau_ff"):
            assert np.isfinite(getattr(cmd, name)).all(), name
        robot.apply(cmd)
    assert ctrl.diagnostics.mpc.found


def test_a_ticks_command_and_diagnostics_stay_as_they_were_after_the_next_tick(flat_robot):
    robot = flat_robot
    ctrl = LocomotionController()
    ctrl.reset(robot.reset(), standing=True)
    skill = GaitSelector().skill(1.0)
    for _ in range(100):
        robot.apply(ctrl.step(robot.read_state(), skill))
    cmd, d = ctrl.step(robot.read_state(), skill), ctrl.diagnostics
    handed = {
        "q_des": cmd.q_des, "dq_des": cmd.dq_des, "tau_ff": cmd.tau_ff, "forces": d.mpc.forces,
        "velocity_world": d.velocity_world_mps, "velocity_ground": d.velocity_ground_mps,
        "ground_up": d.ground_up_world, "leg_modes": d.leg_modes,
    }  # fmt: skip
    kept = {name: value.copy() for name, value in handed.items()}
    robot.apply(cmd)
    for _ in range(20):  # later ticks write their own arrays, never these
        robot.apply(ctrl.step(robot.read_state(), skill))
    for name, value in handed.items():
        np.testing.assert_array_equal(value, kept[name], err_msg=name)


def test_desired_heading_never_runs_further_than_max_heading_error_from_the_measured_one():
    from semloco.control import ControllerConfig
    from semloco.control.stages import MotionTarget, TickEstimate
    from semloco.control.stance_qp import ReferenceIntegrators

    cfg = ControllerConfig()
    refs = ReferenceIntegrators(cfg)
    refs.start_walking(np.eye(3))
    est = TickEstimate(*(np.eye(3),) * 3, *(np.zeros(3),) * 3, 0.27, *(np.zeros(3),) * 3)
    spin = MotionTarget(True, np.zeros(3), 2.0, 0.27, 2.0, 0.08)  # 2 rad/s asked, robot does not turn
    for _ in range(400):
        refs.update(0.0025, est, spin)
    assert refs.yaw_des_rad == pytest.approx(cfg.max_heading_error_rad)
    refs.update(0.0025, est, MotionTarget.balance(0.27))
    assert refs.yaw_des_rad == 0.0
