import numpy as np
import pytest

from semloco.control import GroundEstimator, VelocityEstimator, fit_ground_normal
from semloco.control.estimation import VelocityEstimatorConfig, stance_trust
from semloco.control.geometry import cross, cross_rows, matrix_to_rpy, quat_to_matrix, skew, yaw_cross


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_plane_fit_recovers_a_tilted_ground_and_the_base_height():
    # feet on a plane tilted 10° about y, base 0.27 m above it along the normal
    tilt = _rot_y(np.radians(10.0))
    feet_ground = np.array([[0.18, -0.13, 0.0], [0.18, 0.13, 0.0], [-0.18, -0.13, 0.0], [-0.18, 0.13, 0.0]])
    feet_base = feet_ground @ tilt.T + tilt @ np.array([0.0, 0.0, -0.27])
    up, height = fit_ground_normal(feet_base)
    np.testing.assert_allclose(up, tilt[:, 2], atol=1e-12)
    assert height == pytest.approx(0.27)


def test_ground_estimator_converges_to_the_slope_in_world_frame():
    est = GroundEstimator()
    slope = _rot_y(np.radians(-8.0))
    feet_w = (
        np.array([[0.18, -0.13, 0.0], [0.18, 0.13, 0.0], [-0.18, -0.13, 0.0], [-0.18, 0.13, 0.0]]) @ slope.T
    )
    R_wb = np.eye(3)  # a water-level base above sloped ground
    feet_b = feet_w - np.array([0.0, 0.0, 0.27])
    for _ in range(2000):
        up = est.update(R_wb, feet_b, np.ones(4, bool))
    np.testing.assert_allclose(up, slope[:, 2], atol=1e-6)
    R_wg = est.ground_frame(R_wb)
    np.testing.assert_allclose(R_wg[:, 2], slope[:, 2], atol=1e-6)
    np.testing.assert_allclose(R_wg.T @ R_wg, np.eye(3), atol=1e-12)


def test_velocity_estimator_tracks_leg_kinematics_at_constant_speed():
    est = VelocityEstimator()
    feet = np.array([[0.18, -0.13, -0.27], [0.18, 0.13, -0.27], [-0.18, -0.13, -0.27], [-0.18, 0.13, -0.27]])
    foot_vel = np.tile([-0.8, 0.0, 0.0], (4, 1))  # feet sweep back: base moves forward at 0.8
    acc = np.array([0.0, 0.0, 9.81])
    for _ in range(400):
        v = est.update(0.0025, np.eye(3), acc, np.zeros(3), feet, foot_vel, np.ones(4))
    np.testing.assert_allclose(v, [0.8, 0.0, 0.0], atol=1e-3)


def test_a_sliding_stance_foot_is_left_out_of_the_velocity_past_the_slip_gate():
    feet = np.array([[0.18, -0.13, -0.27], [0.18, 0.13, -0.27], [-0.18, -0.13, -0.27], [-0.18, 0.13, -0.27]])
    foot_vel = np.tile([-0.8, 0.0, 0.0], (4, 1))
    foot_vel[2] = [-0.8, 1.2, 0.0]  # the rear-right foot slides sideways at 1.2 m/s under load
    acc = np.array([0.0, 0.0, 9.81])

    def settled(config):
        est = VelocityEstimator(config)
        est.reset([0.8, 0.0, 0.0])
        for _ in range(400):
            v = est.update(0.0025, np.eye(3), acc, np.zeros(3), feet, foot_vel, np.ones(4))
        return v

    gated = settled(VelocityEstimatorConfig(slip_gate_mps=0.5))
    np.testing.assert_allclose(gated, [0.8, 0.0, 0.0], atol=1e-3)
    # without the gate the slide reads as the trunk moving sideways at a quarter of its speed
    ungated = settled(VelocityEstimatorConfig(slip_gate_mps=np.inf))
    np.testing.assert_allclose(ungated, [0.8, -0.3, 0.0], atol=1e-3)
    # when every foot disagrees with the prediction, the legs win
    est = VelocityEstimator(VelocityEstimatorConfig(slip_gate_mps=0.5))
    standing = np.tile([-0.8, 0.0, 0.0], (4, 1))
    for _ in range(400):
        v = est.update(0.0025, np.eye(3), acc, np.zeros(3), feet, standing, np.ones(4))
    np.testing.assert_allclose(v, [0.8, 0.0, 0.0], atol=1e-3)
    with pytest.raises(ValueError, match="slip_gate_mps"):
        VelocityEstimatorConfig(slip_gate_mps=0.0)


def test_velocity_estimator_integrates_the_accelerometer_without_contacts():
    est = VelocityEstimator()
    acc = np.array([1.0, 0.0, 9.81])  # 1 m/s² forward
    for _ in range(400):
        est.update(0.0025, np.eye(3), acc, np.zeros(3), np.zeros((4, 3)), np.zeros((4, 3)), np.zeros(4))
    assert est.v_world[0] == pytest.approx(1.0, rel=1e-6)


def test_stance_trust_is_low_while_landing_and_lifting():
    s = np.array([0.0, 0.1, 0.5, 0.95])
    np.testing.assert_allclose(stance_trust(s), [0.0, 0.4, 1.0, 0.5])


def test_geometry_helpers_match_numpy():
    rng = np.random.default_rng(0)
    a, b, rows = rng.normal(size=3), rng.normal(size=3), rng.normal(size=(4, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b))
    np.testing.assert_allclose(cross_rows(rows, b), np.cross(rows, b))
    np.testing.assert_allclose(yaw_cross(0.7, rows), np.cross([0.0, 0.0, 0.7], rows))
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b))
    q = rng.normal(size=4)
    R = quat_to_matrix(q)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    roll, pitch, yaw = matrix_to_rpy(R)
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    np.testing.assert_allclose(Rz @ _rot_y(pitch) @ Rx, R, atol=1e-12)
    assert sp == pytest.approx(np.sin(pitch)) and cp > 0
