"""The field task (``semloco/A1Field-v0``): a goal on a field of terrains, reached by steering."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import semloco  # noqa: F401  (registers the ids)
from semloco.envs import make_field_env
from semloco.terrain.field import field_from_mapping

SMALL = field_from_mapping(
    "small",
    {
        "size_m": [12.0, 8.0],
        "cell_m": 2.0,
        "default": "asphalt",
        "start": [2.0, 4.0],
        "goal": [10.0, 4.0],
        "region": [{"terrain": "grass", "polygon": [[6.0, 0.0], [12.0, 0.0], [12.0, 2.0], [6.0, 2.0]]}],
    },
)


@pytest.fixture(scope="module")
def env():
    e = make_field_env(field=SMALL, camera=False, image_size=(64, 48))
    yield e
    e.close()


def test_env_checker_passes_for_the_field_id():
    e = gym.make("semloco/A1Field-v0", field=SMALL, image_size=(64, 48))
    check_env(e.unwrapped, skip_render_check=True)
    obs, _ = e.reset(seed=0)
    assert obs["image"].mean() > 10  # the camera renders the field
    e.close()


def test_the_goal_is_seen_in_the_body_frame_and_walking_to_it_earns_the_progress(env):
    obs, info = env.reset(seed=0)
    assert obs["goal"][0] == pytest.approx(8.0, abs=0.05) and abs(obs["goal"][1]) < 0.05
    assert info["distance_to_goal_m"] == pytest.approx(8.0, abs=0.05) and info["terrain"] == "asphalt"
    total = 0.0
    for _ in range(9):
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        total += reward
        assert reward == info["reward_terms"]["progress"] + info["reward_terms"]["failure"]
    assert not (terminated or truncated) and info["failures"] == 0
    assert 2.0 < 8.0 - info["distance_to_goal_m"] == pytest.approx(total, abs=0.05)
    assert info["path_length_m"] >= 8.0 - info["distance_to_goal_m"]
    # the odometry's estimate of the goal agrees with the truth to a few centimetres per metre
    assert obs["goal"][0] == pytest.approx(info["distance_to_goal_m"], abs=0.2)


def test_turning_rotates_the_goal_in_the_body_frame(env):
    env.reset(seed=1)
    for _ in range(6):
        obs, *_, info = env.step(np.array([0.3, 0.8], np.float32))  # a left turn
    assert info["heading_rad"] > 0.5
    assert info["odom_heading_rad"] == pytest.approx(info["heading_rad"], abs=0.05)
    bearing = math.atan2(obs["goal"][1], obs["goal"][0])
    assert bearing < -0.4  # the goal now lies to the right


def test_reaching_the_goal_ends_the_episode(env):
    env.reset(seed=0, options={"x_m": 8.0, "y_m": 4.0, "heading_rad": 0.0})
    for _ in range(12):
        *_, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        if terminated:
            break
    assert terminated and not truncated and info["goal_reached"] and info["failure"] is None
    assert info["distance_to_goal_m"] <= SMALL.goal_radius_m


def test_walking_off_the_field_is_a_failure_put_back_facing_the_goal_until_the_budget_runs_out():
    e = make_field_env(field=SMALL, camera=False, image_size=(64, 48), max_failures=1)
    try:
        e.reset(seed=0, options={"x_m": 3.0, "y_m": 1.5, "heading_rad": -math.pi / 2})
        for _ in range(6):
            *_, terminated, _, info = e.step(np.array([1.0, 0.0], np.float32))
            if info["failures"]:
                break
        assert not terminated and info["failures"] == 1
        failure = info["failure_log"][0]
        assert failure["kind"] == "off_field" and failure["terrain"] == "asphalt" and failure["y_m"] < 0.25
        goal_bearing = math.atan2(4.0 - info["y_m"], 10.0 - info["x_m"])
        assert info["heading_rad"] == pytest.approx(goal_bearing, abs=0.1)  # put back facing the goal
        assert info["y_m"] >= 0.95  # a metre inside the field
        e.reset(seed=0, options={"x_m": 3.0, "y_m": 1.5, "heading_rad": -math.pi / 2})
        e.max_failures = 0
        for _ in range(6):
            *_, terminated, _, info = e.step(np.array([1.0, 0.0], np.float32))
            if terminated:
                break
        assert terminated and info["failure"]["kind"] == "off_field" and info["failures"] == 1
        with pytest.raises(RuntimeError, match="call reset"):
            e.step(np.array([1.0, 0.0], np.float32))
    finally:
        e.close()


def test_bad_field_env_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="steered by skills"):
        make_field_env(field=SMALL, action_mode="motor")
    with pytest.raises(TypeError, match="trail belong to trails"):
        make_field_env(field=SMALL, trail="falls_rock")
    with pytest.raises(ValueError, match="unknown field 'atlantis'"):
        make_field_env(field="atlantis")
    e = make_field_env(field=SMALL, camera=False, image_size=(64, 48))
    try:
        with pytest.raises(ValueError, match=r"start \(0.5, 4.0\) must lie 1.0 m inside field 'small'"):
            e.reset(seed=0, options={"x_m": 0.5})
    finally:
        e.close()


def test_field_envs_step_in_an_async_vector_env():
    vec = gym.vector.AsyncVectorEnv(
        [
            lambda: gym.make("semloco:semloco/A1Field-v0", field="open_meadow", image_size=(64, 48))
            for _ in range(2)
        ],
        context="spawn",
    )
    try:
        obs, _ = vec.reset(seed=[0, 1])
        for _ in range(2):
            obs, rewards, *_ = vec.step(np.array([[1.0, 0.0], [0.5, 0.2]], np.float32))
        assert obs["goal"].shape == (2, 2) and obs["image"].shape == (2, 48, 64, 3) and rewards.shape == (2,)
    finally:
        vec.close()


def test_tiles_culled_outside_the_view_leave_every_frame_unchanged():
    from semloco.robot.a1 import FRONT_CAMERA
    from semloco.sensors.camera import MujocoCamera

    e = make_field_env(field="road_around_deep_grass", image_size=(96, 64), action_mode="skill")
    try:
        e.reset(seed=0)
        w = e.world
        plain = MujocoCamera(
            w.model, e.robot.data, FRONT_CAMERA, 96, 64, geom_labels=w.geom_labels,
            background_label=w.background_label(), hfield_versions=w.hfield_versions,
            samples=e.config.camera_samples,
        )  # fmt: skip
        culled = []
        for k in range(12):  # turning both ways, across tile edges (new tiles uploaded when seen)
            e.step(np.array([1.0, 0.6 if k < 6 else -0.6, 2.95, 0.15, 0.28], np.float32))
            a, b = e.camera.read(labels=True), plain.read(labels=True)
            np.testing.assert_array_equal(a.rgb, b.rgb)
            np.testing.assert_array_equal(a.labels, b.labels)
            culled.append(int(np.isin(e.camera.outside_view(), w.tile_geoms).sum()))
        assert min(culled) > 0 and max(culled) < len(w.tile_geoms)
        plain.close()
    finally:
        e.close()


def test_a_camera_refuses_cull_ids_that_are_no_geoms():
    from semloco.robot.a1 import FRONT_CAMERA
    from semloco.sensors.camera import MujocoCamera

    e = make_field_env(field=SMALL, camera=False, image_size=(64, 48))
    try:
        with pytest.raises(ValueError, match="cull_geoms must be geom ids"):
            MujocoCamera(e.world.model, e.robot.data, FRONT_CAMERA, 64, 48, cull_geoms=[e.world.model.ngeom])
    finally:
        e.close()
