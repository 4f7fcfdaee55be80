"""Steering from the robot's own estimate: no non-privileged policy reads the true position."""

import numpy as np
import pytest

from semloco.control import Skill
from semloco.control.gait import GaitParams
from semloco.envs import make_terrain_env
from semloco.policies import REGISTRY, LearnedSpeed, from_callable, make_policy

OBS = {
    "image": np.zeros((240, 424, 3), np.uint8),
    "proprio": np.r_[np.zeros(24), 1.0, np.zeros(13)].astype(np.float32),
}
ODOM = {"odom_x_m": 3.1, "odom_y_m": 0.2, "odom_heading_rad": 0.05}
TRUTH_A = {"x_m": 3.0, "y_m": 0.2, "distance_m": 1.5, "speed_mps": 0.8}
TRUTH_B = {"x_m": 41.0, "y_m": -1.4, "distance_m": 39.5, "speed_mps": 1.9}


def _non_privileged():
    named = [make_policy(k.name) for k in REGISTRY.kinds() if k.argument is None and not k.privileged]
    speed = lambda image: 1.3  # noqa: E731  (a learned policy's image -> speed)
    learned = [LearnedSpeed(k, speed, k) for k in ("learned", "speed-only", "gait-only")]
    user = [
        from_callable(speed),
        from_callable(lambda obs: Skill(0.7, 0.1, GaitParams(3.0, 0.15, 0.28)), returns="skill"),
    ]
    return [*named, make_policy("fixed:1.2"), *learned, *user]


def test_no_non_privileged_policy_command_depends_on_the_true_position():
    policies = _non_privileged()
    assert len(policies) == 10
    for policy in policies:
        a = policy(OBS, {**TRUTH_A, **ODOM})
        b = policy(OBS, {**TRUTH_B, **ODOM})
        np.testing.assert_array_equal(a, b, err_msg=policy.name)


def test_policies_steer_by_the_odometry():
    for policy in [*_non_privileged()[:-1], make_policy("oracle")]:  # the user's Skill keeps its yaw
        left = policy(OBS, {**TRUTH_A, **ODOM, "odom_y_m": 0.3})[1]
        right = policy(OBS, {**TRUTH_A, **ODOM, "odom_y_m": -0.3})[1]
        turned = policy(OBS, {**TRUTH_A, **ODOM, "odom_y_m": 0.0, "odom_heading_rad": 0.2})[1]
        assert left < 0 < right and turned < 0, policy.name


def test_env_odometry_starts_at_the_reset_pose_tracks_the_walk_and_repeats_for_a_seed():
    env = make_terrain_env(trail="grass", action_mode="speed", camera=False, terrain_seed=5)
    try:
        runs = []
        for _ in range(2):
            _, info = env.reset(seed=3)
            # from where it was placed; the settled trunk stands within a few cm of it
            assert (info["odom_x_m"], info["odom_y_m"]) == (env.world.layout.config.start_x_m, 0.0)
            assert abs(info["x_m"] - info["odom_x_m"]) < 0.03
            assert abs(info["odom_heading_rad"]) < 1e-3  # counted from the settled pose
            rows = []
            for _ in range(6):
                _, _, terminated, _, info = env.step(np.array([0.8, 0.0], np.float32))
                assert not terminated
                rows.append([info[k] for k in ("x_m", "y_m", "odom_x_m", "odom_y_m", "odom_heading_rad")])
            runs.append(np.array(rows))
    finally:
        env.close()
    np.testing.assert_array_equal(runs[0], runs[1])
    x, y, ox, oy, _ = runs[0][-1]
    assert x - runs[0][0][0] > 0.5  # it walked
    assert ox != x and abs(ox - x) < 0.25 and abs(oy - y) < 0.1  # an estimate, close to the truth


@pytest.mark.parametrize("key", ["odom_x_m", "odom_y_m", "odom_heading_rad"])
def test_the_sim_env_documents_every_odometry_key(key):
    import semloco.envs.env as module

    assert f"``{key}``" in module.__doc__


def test_a_put_back_on_stones_restarts_the_heading_from_the_trail_not_from_the_settled_pose():
    # settling on gravel turns the robot by a few degrees; steering from that pose as heading 0
    # walked it off the trail, so the put-back counts heading and offset from the trail itself.
    # On the height field's prisms the settling feet catch and turn it most: the case to test
    from semloco.terrain.layouts import WorldConfig

    env = make_terrain_env(
        trail="falls_gravel", action_mode="skill", camera=False, terrain_seed=1001,
        world_config=WorldConfig(foot_contact="hfield"),
    )  # fmt: skip
    try:
        env.reset(seed=0)
        turns = []
        for x_m in (9.5, 27.7, 55.0):
            env.robot.data.qpos[0] = x_m
            obs, odometry = env.recover()
            state = env.robot.privileged_state()
            w, qx, qy, qz = state.base_quat_wxyz
            true_yaw = np.arctan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
            turns.append(abs(true_yaw))
            assert abs(odometry["odom_heading_rad"] - true_yaw) < 2e-3
            assert odometry["odom_y_m"] == pytest.approx(state.base_pos_m[1], abs=1e-6)
            np.testing.assert_array_equal(obs["proprio"], env._proprio)  # the standing robot's
    finally:
        env.close()
    assert max(turns) > 0.02  # the stones did turn it (the case the rule is for)


def test_the_operator_steers_by_the_true_pose_and_leaves_speed_and_gait_to_the_policy():
    from semloco.bench.steering import operator_steers
    from semloco.policies import steer_to_centre_line
    from semloco.robot.types import PrivilegedState

    yaw = 0.1  # the robot is 0.3 m left of the centre line, turned 0.1 rad further left
    truth = PrivilegedState(
        base_pos_m=np.array([12.0, 0.3, 0.28]),
        base_quat_wxyz=np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]),
        base_lin_vel_world_mps=np.zeros(3),
        base_ang_vel_world_radps=np.zeros(3),
        foot_pos_world_m=np.zeros((4, 3)),
        foot_ground_geoms=("", "", "", ""),
        trunk_ground_contact=False,
    )
    policy = make_policy("fixed-slow")
    action = policy(OBS, {**TRUTH_A, **ODOM, "odom_y_m": -0.5})  # its odometry says: right of it
    steered = operator_steers(action, truth)
    assert steered[1] == pytest.approx(steer_to_centre_line(0.3, yaw)) and steered[1] < 0 < action[1]
    np.testing.assert_array_equal(np.delete(steered, 1), np.delete(action, 1))


def test_an_unknown_steering_is_refused_before_any_walking():
    from semloco.bench.trail import TrailRun, run_trail_bench

    with pytest.raises(ValueError, match="steering"):
        run_trail_bench(["fixed-slow"], "mixed_short", steering="autopilot")
    with pytest.raises(ValueError, match="steering"):
        TrailRun("fixed-slow", "mixed_short", 0, steering="autopilot")
