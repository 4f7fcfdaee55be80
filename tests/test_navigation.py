"""Steering to a goal: the camera's ground projection, the local speed map, the navigator's
choices, its blindness to ground truth, and the privileged planner."""

import copy
import dataclasses
import math

import numpy as np
import pytest

from semloco.control.gait import GaitSelector
from semloco.envs import make_field_env
from semloco.perception.ground_map import CameraMount, LocalSpeedMap, attitude_rp, ground_points
from semloco.policies import make_policy
from semloco.policies.navigation import (
    NavigatorConfig,
    SpeedMapNavigator,
    StraightToGoal,
    approach_speed,
    cost_to_go,
)
from semloco.policies.planner import FieldPlanner, PlannerRoute, plan_fastest_path
from semloco.terrain import load_catalogue
from semloco.terrain.field import field_from_mapping, load_field


class HalfSlowSpeedMap:
    """A stand-in speed policy: the left half of every frame slow, the right half fast."""

    image_size = (96, 64)
    crop_top_frac = 0.0

    def speed_map(self, image):
        out = np.full((16, 24), 1.5, np.float32)
        out[:, :12] = 0.5
        return out

    def __call__(self, image):
        return 1.0


def test_a_pixel_ray_meets_the_ground_where_the_pinhole_geometry_says():
    mount = CameraMount()
    (centre,), valid = ground_points(mount, (424, 240), [212.0], [120.0], base_height_m=0.29)
    height = 0.29 + 0.03 + 0.0  # the camera above the ground
    # the optical axis is pitched 5° down (the MJCF's xyaxes)
    expected = 0.27 + 0.9962 * height / 0.0872
    assert valid[0] and centre[0] == pytest.approx(expected, rel=1e-3) and abs(centre[1]) < 1e-9
    (left,), _ = ground_points(mount, (424, 240), [0.0], [239.0], base_height_m=0.29)
    assert left[1] > 0.0  # the image's left edge sees the robot's left
    _, up = ground_points(mount, (424, 240), [212.0], [10.0], base_height_m=0.29)
    assert not up[0]  # above the horizon: no ground
    (nose_down,), _ = ground_points(mount, (424, 240), [212.0], [120.0], 0.29, pitch_rad=0.1)
    assert nose_down[0] < centre[0]
    assert attitude_rp((math.cos(0.05), 0.0, math.sin(0.05), 0.0)) == pytest.approx((0.0, 0.1))


def test_projected_label_pixels_land_on_their_class_on_the_field():
    from semloco.robot import MujocoRobot
    from semloco.robot.a1 import FRONT_CAMERA
    from semloco.sensors import MujocoCamera
    from semloco.terrain.world import TiledWorld

    catalogue = load_catalogue()
    field = load_field("road_around_deep_grass", catalogue)
    world = TiledWorld.of_field(field, catalogue, seed=1)
    x, y, yaw = 4.0, 2.0, math.radians(30)  # on the road, looking across it into the grass
    world.reset(x, y)
    robot = MujocoRobot(world.model)
    robot.reset(base_pos_m=(x, y, 0.29), base_quat_wxyz=(math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)))
    camera = MujocoCamera(
        world.model, robot.data, FRONT_CAMERA, 212, 120,
        geom_labels=world.geom_labels, background_label=world.background_label(),
        hfield_versions=world.hfield_versions,
    )  # fmt: skip
    labels = camera.read(labels=True).labels
    camera.close()
    V, U = np.mgrid[0:120:4, 0:212:4] + 0.5
    truth = robot.privileged_state()
    roll, pitch = attitude_rp(truth.base_quat_wxyz)
    points, valid = ground_points(CameraMount(), (212, 120), U.ravel(), V.ravel(), 0.29, roll, pitch, 5.0)
    c, s = math.cos(yaw), math.sin(yaw)
    wx, wy = x + c * points[:, 0] - s * points[:, 1], y + s * points[:, 0] + c * points[:, 1]
    seen = labels[V.astype(int).ravel(), U.astype(int).ravel()][valid]
    expected = [catalogue[field.terrain_at(a, b)].rugd_id for a, b in zip(wx[valid], wy[valid], strict=True)]
    assert valid.sum() > 300 and len(set(expected)) == 3  # road, grass and deep grass in view
    assert np.mean(seen == np.array(expected)) > 0.95


def test_the_local_map_keeps_the_newest_speed_of_a_cell_and_forgets_stale_ones():
    local = LocalSpeedMap(cell_m=0.5, memory_frames=2)
    local.add(np.array([[0.1, 0.1], [0.2, 0.2], [3.0, 0.0]]), np.array([0.4, 0.6, 1.2]))
    assert local.speed_at(0.3, 0.3) == pytest.approx(0.5) and local.speed_at(3.1, 0.1) == 1.2
    local.add(np.array([[0.1, 0.1]]), np.array([1.0]))
    assert local.speed_at(0.0, 0.0) == 1.0 and local.speed_at(9.0, 9.0) is None
    local.add(np.zeros((0, 2)), np.zeros(0))
    assert local.speed_at(3.1, 0.1) is None and local.speed_at(0.0, 0.0) == 1.0  # seen 2 frames ago: gone
    assert len(local) == 1


def test_the_cost_to_go_runs_round_a_slow_band_it_has_seen():
    local = LocalSpeedMap(cell_m=0.25)
    xs, ys = np.meshgrid(np.arange(2.0, 7.0, 0.1), np.arange(-3.0, 3.0, 0.1))
    local.add(np.column_stack([xs.ravel(), ys.ravel()]), np.full(xs.size, 0.5))  # a slow band across
    config = NavigatorConfig(unknown_speed_mps=1.0, plan_margin_m=6.0, clearance_m=0.0)
    to_go = cost_to_go(local, (0.0, 0.0), (8.0, 0.0), config)
    straight_through_s = 2.0 / 1.0 + 5.0 / 0.5 + 1.0 / 1.0
    assert to_go.at(8.0, 0.0) == 0.0
    assert to_go.at(0.0, 0.0) < straight_through_s  # round the band's end is faster
    assert to_go.at(0.0, 0.0) > 8.0  # but longer than the straight way at full speed
    # keeping half a metre clear of the band makes the way round longer still
    wide = cost_to_go(local, (0.0, 0.0), (8.0, 0.0), dataclasses.replace(config, clearance_m=0.5))
    assert wide.at(0.0, 0.0) > to_go.at(0.0, 0.0)


def test_the_navigator_turns_towards_the_faster_side_of_its_speed_map():
    field = field_from_mapping(
        "open",
        {
            "size_m": [20.0, 20.0],
            "cell_m": 2.0,
            "default": "asphalt",
            "start": [2.0, 10.0],
            "goal": [18.0, 10.0],
        },
    )
    env = make_field_env(field=field, camera=False, image_size=(96, 64), action_mode="skill")
    try:
        nav = SpeedMapNavigator("navigator", HalfSlowSpeedMap())
        obs, info = env.reset(seed=0)
        nav.reset(env)
        actions = []
        for _ in range(4):
            action = nav(obs, info)
            actions.append(action)
            obs, *_, info = env.step(action)
        yaw = np.array([a[1] for a in actions])
        assert np.all(yaw < 0.0)  # the fast half is the image's right: it turns right
        assert len(nav.local_map) > 50
        gait = nav.selector.gait(float(actions[0][0]))
        np.testing.assert_allclose(
            actions[0][2:], [gait.stepping_frequency_hz, gait.swing_height_m, gait.base_height_m], rtol=1e-6
        )
    finally:
        env.close()


@pytest.mark.parametrize("kind", ["navigator", "straight-to-goal"])
def test_the_field_policies_read_no_ground_truth(kind):
    # the stand-in speed model ignores the pixels: no camera needed to see what the policy reads
    env = make_field_env(
        field="road_around_deep_grass", camera=False, image_size=(96, 64), action_mode="skill"
    )
    cls = SpeedMapNavigator if kind == "navigator" else StraightToGoal
    try:
        policy = cls(kind, HalfSlowSpeedMap())
        obs, info = env.reset(seed=0)
        policy.reset(env)
        privileged = env.unwrapped.privileged_info_keys
        rng = np.random.default_rng(0)
        for _ in range(4):
            twin = copy.deepcopy(policy)
            lied = dict(info)
            for key in privileged:
                lied[key] = (
                    rng.normal(size=3)
                    if key == "labels"
                    else ("lava" if isinstance(info.get(key), str) else rng.normal())
                )
            action = policy(obs, info)
            np.testing.assert_array_equal(action, twin(obs, lied))
            obs, *_, info = env.step(action)
        assert set(privileged) - {"labels"} <= set(info)  # every key the env gives was perturbed
    finally:
        env.close()


def test_the_privileged_planner_takes_the_road_round_the_deep_grass_and_the_straight_way_over_open_grass():
    shipped = load_catalogue()
    # the field's premise: grass faster than deep grass, so the last metres to the goal go round
    # the deep grass too (where the two are as fast, the planner may cut that corner)
    catalogue = {**shipped, "grass": dataclasses.replace(shipped["grass"], max_safe_speed_mps=1.25)}
    assert catalogue["grass"].max_safe_speed_mps > catalogue["deep_grass"].max_safe_speed_mps
    road = load_field("road_around_deep_grass", catalogue)
    path = plan_fastest_path(road, catalogue, road.start_xy_m, road.goal_xy_m)
    middle = path[(path[:, 0] > 8.0) & (path[:, 0] < 32.0)]
    assert len(middle) > 10 and np.all(middle[:, 1] < 4.0 - 0.5)  # on the asphalt, clear of the grass
    meadow = load_field("open_meadow", catalogue)
    path = plan_fastest_path(meadow, catalogue, meadow.start_xy_m, meadow.goal_xy_m)
    length = np.hypot(*np.diff(path, axis=0).T).sum()
    assert length == pytest.approx(math.dist(meadow.start_xy_m, meadow.goal_xy_m), rel=0.02)
    assert make_policy("field-planner").needs_image is False


def test_the_camera_constants_are_the_shipped_models():
    import mujoco

    from semloco.resources import a1_model_path
    from semloco.robot import a1

    model = mujoco.MjModel.from_xml_path(str(a1_model_path()))
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, a1.FRONT_CAMERA)
    np.testing.assert_allclose(model.cam_pos[cam], a1.FRONT_CAMERA_POS_B_M, atol=1e-9)
    assert model.cam_fovy[cam] == pytest.approx(a1.FRONT_CAMERA_FOVY_DEG)
    axes = np.array(model.cam_mat0[cam]).reshape(3, 3).T  # rows: the camera's x, y, z in its body
    right, up = a1.FRONT_CAMERA_XYAXES_B
    np.testing.assert_allclose(axes[0], right / np.linalg.norm(right), atol=1e-4)
    np.testing.assert_allclose(axes[1], up / np.linalg.norm(up), atol=1e-4)


def test_the_final_approach_walks_on_at_a_goal_ahead_and_slows_for_one_off_to_the_side():
    assert approach_speed(np.array([1.5, 0.3]), 1.1, 20.0) == 1.1  # 11° off: walk on
    assert approach_speed(np.array([1.5, 1.0]), 1.1, 20.0) == 0.5  # 34° off: slowest, tightest turn
    assert approach_speed(np.array([-1.0, 0.0]), 1.1, 20.0) == 0.5  # passed: turn back slowly
    with pytest.raises(ValueError, match="approach_cone_deg"):
        NavigatorConfig(approach_cone_deg=-1.0)


def test_the_planner_route_follows_the_planner_s_path_at_the_learned_speed():
    env = make_field_env(
        field="road_around_deep_grass", camera=False, image_size=(96, 64), action_mode="skill"
    )
    try:
        obs, info = env.reset(seed=0)
        planner = FieldPlanner("field-planner", GaitSelector())
        route = PlannerRoute("planner-route", lambda image: 0.8)
        planner.reset(env)
        route.reset(env)
        np.testing.assert_array_equal(route.path_xy_m, planner.path_xy_m)
        a, b = planner(obs, info), route(obs, info)
        assert a[1] == b[1]  # the same heading towards the same path
        # the learned speed, not asphalt's safe one
        assert b[0] == pytest.approx(0.8) and a[0] == pytest.approx(1.5)
        assert route.needs_image and not planner.needs_image
    finally:
        env.close()


def test_the_planner_takes_from_a_sweep_the_safe_speed_that_made_most_progress(tmp_path):
    import json

    runs = [
        {"terrain": "grass", "speed_mps": v, "trial": k, "success": ok, "x_m": 10.0, "time_s": 10.0 / rate}
        for v, ok, rate in ((0.5, True, 0.53), (0.75, True, 0.70), (1.0, True, 0.48), (1.25, False, 0.34))
        for k in range(2)
    ]
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps({"runs": runs}))
    planner = make_policy(f"field-planner:{sweep}")
    assert planner.speeds_mps == {"grass": 0.75}  # 1.0 is safe, but the stems hold it to 0.48 m/s
    env = make_field_env(field="open_meadow", camera=False, image_size=(96, 64), action_mode="skill")
    try:
        obs, info = env.reset(seed=0)
        planner.reset(env)
        assert planner(obs, info)[0] == pytest.approx(0.75)
    finally:
        env.close()
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match="not a safe-speed sweep report"):
        make_policy(f"field-planner:{tmp_path / 'bad.json'}")
    with pytest.raises(ValueError, match="give a safe-speed sweep report"):
        make_policy("field-planner:")


def test_the_planner_keeps_clear_of_the_field_edge():
    catalogue = load_catalogue()
    edge = field_from_mapping(
        "edge",
        {"size_m": [20.0, 8.0], "cell_m": 2.0, "default": "asphalt", "start": [2.0, 0.8]}
        | {"goal": [18.0, 0.8]},
    )
    path = plan_fastest_path(edge, catalogue, edge.start_xy_m, edge.goal_xy_m, clearance_m=1.0)
    middle = path[(path[:, 0] > 5.0) & (path[:, 0] < 15.0)]
    assert len(middle) > 10 and middle[:, 1].min() >= 1.0  # not along the edge the start and goal lie by
