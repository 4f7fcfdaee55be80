import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import semloco
from semloco.envs import EnvConfig, RecoverFromFailures, make_terrain_env
from semloco.sim.failures import Failure
from semloco.terrain.rugd import RUGD_SKY

SHORT = "mixed_short"


@pytest.fixture(scope="module")
def env():
    e = make_terrain_env(trail=SHORT, image_size=(160, 96))
    yield e
    e.close()


@pytest.mark.parametrize("env_id", [i for i in semloco.envs.ENV_IDS if "Field" not in i])
def test_env_checker_passes_for_both_trail_ids(env_id):
    e = gym.make(env_id, trail=SHORT, image_size=(96, 64))
    check_env(e.unwrapped, skip_render_check=True)
    e.close()


def test_gym_make_works_after_import_and_steps_walk_forward():
    e = gym.make("semloco/A1Terrain-v0", trail=SHORT, image_size=(96, 64))
    obs, info = e.reset(seed=0)
    assert obs["image"].shape == (64, 96, 3) and obs["image"].dtype == np.uint8
    assert obs["proprio"].shape == (38,)
    assert info["terrain"] == "asphalt"
    for _ in range(6):
        obs, reward, terminated, _, info = e.step(np.array([1.0, 0.0], np.float32))
    assert not terminated and info["distance_m"] > 1.0
    assert reward == pytest.approx(info["reward_terms"]["progress"] + info["reward_terms"]["failure"])
    assert obs["image"].mean() > 10  # a real render
    e.close()


def test_same_seed_gives_the_same_trajectory(env):
    def rollout():
        env.reset(seed=7)
        xs = []
        for _ in range(3):
            obs, *_, info = env.step(np.array([0.8, 0.1], np.float32))
            xs.append((info["x_m"], info["y_m"], obs["proprio"].copy(), obs["image"].copy()))
        return xs

    a, b = rollout(), rollout()
    for (xa, ya, pa, ia), (xb, yb, pb, ib) in zip(a, b, strict=True):
        assert xa == xb and ya == yb
        np.testing.assert_array_equal(pa, pb)
        np.testing.assert_array_equal(ia, ib)


VECTOR_SCRIPT = """
import sys
import numpy as np, gymnasium as gym, semloco
context, parent = sys.argv[1], sys.argv[2]
options = {"trail": "asphalt", "image_size": (64, 48)}
if parent == "rendered":
    e = gym.make("semloco/A1Terrain-v0", **options)
    e.reset(seed=0)
kwargs = {} if context == "default" else {"vector_kwargs": {"context": context}}
vec = gym.make_vec("semloco/A1Terrain-v0", num_envs=2, vectorization_mode="async", **options, **kwargs)
try:
    obs, _ = vec.reset(seed=[0, 1])
    obs, rewards, *_ = vec.step(np.array([[1.0, 0.0], [0.5, 0.0]], np.float32))
    print("STEPPED", obs["image"].shape, bool(obs["image"].any()), rewards.shape)
except Exception as err:
    print("ERROR", type(err).__name__, err)
finally:
    vec.close()
"""


@pytest.mark.parametrize(
    "context, parent, expected",
    [
        ("default", "fresh", "STEPPED (2, 48, 64, 3) True (2,)"),  # gymnasium's default: fork
        ("spawn", "fresh", "STEPPED (2, 48, 64, 3) True (2,)"),
        ("default", "rendered", "ERROR RenderBackendError"),
    ],
)
def test_async_vector_envs_step_and_a_fork_after_rendering_is_refused_naming_spawn(context, parent, expected):
    # in a subprocess with a timeout: a worker that hangs in the GL library fails the test, not the run
    out = subprocess.run(
        [sys.executable, "-c", VECTOR_SCRIPT, context, parent], capture_output=True, text=True, timeout=240
    )
    lines = [line for line in out.stdout.splitlines() if line.startswith(("STEPPED", "ERROR"))]
    assert lines and lines[-1].startswith(expected), out.stdout + out.stderr[-3000:]
    if expected.startswith("ERROR"):
        assert "'context': 'spawn'" in lines[-1]


@pytest.mark.parametrize(
    "action, message",
    [
        (np.array([2.5, 0.0]), "outside the action space at index \\[0\\]"),
        (np.array([1.0, np.nan]), "not finite"),
        (np.array([1.0]), "shape"),
        (np.array([1.0, 0.0, 3.0, 0.1, 0.28]), r"shape \(2,\), got \(5,\): .* is for action_mode='skill'"),
    ],
)
def test_bad_actions_are_rejected_by_name(env, action, message):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_bad_constructor_arguments_are_rejected():
    with pytest.raises(ValueError, match="unknown trail"):
        make_terrain_env(trail="atlantis")
    with pytest.raises(ValueError, match="action_mode"):
        make_terrain_env(trail=SHORT, action_mode="teleport")
    with pytest.raises(ValueError, match="render_mode"):
        make_terrain_env(trail=SHORT, render_mode="3d")


def test_camera_labels_see_the_ground_class_and_the_sky(env):
    env.reset(seed=0)
    frame = env.camera.read(labels=True, depth=True)
    h = frame.labels.shape[0]
    assert np.all(frame.labels[int(0.9 * h) :] == env.world.catalogue["asphalt"].rugd_id)
    assert (frame.labels[: h // 4] == RUGD_SKY).mean() > 0.9
    assert np.isfinite(frame.depth).all() and frame.depth[-1].mean() < frame.depth[h // 2].mean()


def test_recover_wrapper_puts_the_robot_back_and_counts_failures():
    e = RecoverFromFailures(make_terrain_env(trail=SHORT, action_mode="motor", image_size=(64, 48)))
    e.reset(seed=0)
    limp = {k: np.zeros(12, np.float32) for k in ("q_des", "dq_des", "kp", "kd", "tau_ff")}
    limp["q_des"] = np.clip(limp["q_des"], e.action_space["q_des"].low, e.action_space["q_des"].high)
    info = {}
    for _ in range(1200):  # a limp robot collapses within a second or two
        _, reward, terminated, _, info = e.step(limp)
        if info["failures"]:
            break
    assert info["failures"] == 1 and not terminated
    assert info["failure_log"][0]["kind"] == "fall" and reward < 0
    assert e.unwrapped.robot.privileged_state().base_pos_m[2] > 0.2  # standing again
    e.close()


@pytest.mark.parametrize("speed_mps, expected", [(0.35, "stuck"), (0.25, None)])
def test_the_stuck_rule_judges_slow_progress_only_while_asked_to_move(speed_mps, expected):
    # a 1 s window that asks for 0.6 m: a robot walking at 0.35 m/s is held below that rate,
    # and a command under 0.3 m/s is not asking to move at all
    e = make_terrain_env(trail=SHORT, camera=False, stuck_window_s=1.0, stuck_progress_m=0.6)
    e.reset(seed=0)
    failure = None
    for _ in range(9):  # 3 s
        _, _, terminated, _, info = e.step(np.array([speed_mps, 0.0], np.float32))
        if terminated:
            failure = info["failure"]
            break
    assert (failure and failure["kind"]) == expected
    if expected:
        assert "in 1 s" in failure["reason"] and failure["t_s"] >= 1.0
    e.close()


def test_human_render_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    e = make_terrain_env(trail=SHORT, render_mode="human", image_size=(64, 48))
    e.reset(seed=0)
    with pytest.raises(RuntimeError, match="display"):
        e.render()
    e.close()


def test_rgb_array_render_is_the_chase_view():
    e = make_terrain_env(trail=SHORT, render_mode="rgb_array", image_size=(64, 48))
    e.reset(seed=0)
    frame = e.render()
    assert frame.shape == (480, 640, 3) and frame.std() > 5
    e.close()


def test_unknown_env_options_are_named_with_the_accepted_ones():
    with pytest.raises(TypeError, match=r"unknown env option\(s\) seed, trial; accepted: .*\btrail\b"):
        make_terrain_env(trial=SHORT, seed=3)
    accepted = r"accepted: config, render_mode, trail, action_mode"
    with pytest.raises(TypeError, match=r"unknown env option\(s\) colour; " + accepted):
        gym.make("semloco/A1Terrain-v0", colour="red")


def test_env_config_builds_the_env_and_keywords_set_fields_on_it():
    config = EnvConfig(trail=SHORT, action_mode="skill", image_size=(64, 48), camera=False)
    e = gym.make("semloco/A1Terrain-v0", config=config, terrain_seed=2)
    env = e.unwrapped
    assert env.config == EnvConfig(
        trail=SHORT, action_mode="skill", image_size=(64, 48), camera=False, terrain_seed=2
    )
    assert env.action_mode == "skill" and env.world.seed == 2
    assert env.observation_space["image"].shape == (48, 64, 3)
    e.close()


@pytest.mark.parametrize(
    "field, value",
    [
        ("action_mode", "teleport"),
        ("image_size", (0, 48)),
        ("image_size", (64,)),
        ("terrain_seed", 1.5),
        ("max_episode_s", -1.0),
        ("stuck_window_s", 0.0),
        ("stuck_progress_m", float("nan")),
        ("failure_penalty", float("inf")),
    ],
)
def test_env_config_rejects_a_bad_value_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        EnvConfig(**{field: value})


def test_a_fall_is_reported_with_its_time_and_terrain():
    e = make_terrain_env(trail=SHORT, action_mode="motor", camera=False)
    e.reset(seed=0)
    limp = {k: np.zeros(12, np.float32) for k in ("q_des", "dq_des", "kp", "kd", "tau_ff")}
    limp["q_des"] = np.clip(limp["q_des"], e.action_space["q_des"].low, e.action_space["q_des"].high)
    for _ in range(1200):  # a limp robot collapses within a second or two
        *_, terminated, _, info = e.step(limp)
        if terminated:
            break
    failure = info["failure"]
    assert terminated and failure["kind"] == "fall" and failure["terrain"] == "asphalt"
    assert 0.0 < failure["t_s"] <= info["time_s"]
    assert Failure.from_json(failure).to_json() == failure
    e.close()


def test_an_env_without_camera_builds_no_renderer_and_no_textures_until_asked():
    e = make_terrain_env(trail=SHORT, action_mode="skill", image_size=(64, 48), camera=False)
    try:
        obs, _ = e.reset(seed=0)
        assert e.backend._camera is None and not e.world.textures_painted
        assert obs["image"].shape == (48, 64, 3) and not obs["image"].any()  # the documented black image
        frame = e.camera.read()  # built on first use, with its textures
        assert e.world.textures_painted and frame.rgb.shape == (48, 64, 3) and frame.rgb.any()
    finally:
        e.close()


def test_camera_samples_change_the_edges_of_a_frame_and_leave_the_model_as_it_was():
    frames = []
    for samples in (0, 4):
        e = make_terrain_env(trail=SHORT, action_mode="skill", image_size=(96, 64), camera_samples=samples)
        try:
            e.reset(seed=0)
            frames.append(e.camera.read().rgb.astype(int))
            assert e.world.model.vis.quality.offsamples == 4  # set only while the renderer was made
        finally:
            e.close()
    diff = np.abs(frames[0] - frames[1])
    assert 0 < np.count_nonzero(diff.max(axis=-1)) < 0.5 * diff.shape[0] * diff.shape[1]
    with pytest.raises(ValueError, match="camera_samples"):
        EnvConfig(camera_samples=-1)


def test_the_physics_does_not_depend_on_rendering():
    runs = []
    for camera in (True, False):
        e = make_terrain_env(trail=SHORT, action_mode="skill", image_size=(64, 48), camera=camera)
        try:
            obs, _ = e.reset(seed=3)
            steps = []
            for _ in range(4):
                obs, reward, _, _, info = e.step(np.array([1.0, 0.1, 2.5, 0.12, 0.28], np.float32))
                steps.append((obs["proprio"].tobytes(), reward, info["x_m"], info["y_m"], info["energy_j"]))
            runs.append(steps)
        finally:
            e.close()
    assert runs[0] == runs[1]
