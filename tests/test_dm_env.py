"""The dm_env interface: dm_env's own contract tests, and the same episodes as the Gymnasium env."""

import unittest

import numpy as np
import pytest

dm_env = pytest.importorskip("dm_env")
test_utils = pytest.importorskip("dm_env.test_utils")  # needs dm-tree (the dev extra)

from semloco.envs import A1TerrainDmEnv, make_terrain_env  # noqa: E402

# a short trail, no camera and a tiny image: each env builds in about a second
SMALL = {"trail": "mixed_short", "camera": False, "image_size": (8, 6)}
TRUNCATES_AFTER_STEPS = 4  # 1 s at one skill period (0.3325 s) a step


def limp(spec) -> dict:
    """A motor command with no gains and no torque: the robot collapses (a fall, ~80 ticks)."""
    action = {key: np.zeros(s.shape, s.dtype) for key, s in spec.items()}
    action["q_des"] = spec["q_des"].generate_value()
    return action


class SpeedModeFollowsTheDmEnvContract(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """Episodes that end by truncation (``max_episode_s``)."""

    def make_object_under_test(self):
        return A1TerrainDmEnv(max_episode_s=1.0, seed=0, **SMALL)

    def make_action_sequence(self):
        for _ in range(2 * TRUNCATES_AFTER_STEPS + 2):  # through a LAST step into a new episode
            yield np.array([0.5, 0.0], np.float32)

    def test_truncation_is_a_last_step_whose_future_still_counts(self):
        step = self.reset_environment()
        kinds = []
        while not step.last():
            step = self.step_environment(np.array([0.5, 0.0], np.float32))
            kinds.append(step.step_type)
        assert kinds == [dm_env.StepType.MID] * (TRUNCATES_AFTER_STEPS - 1) + [dm_env.StepType.LAST]
        assert step.discount == 1.0 and self.environment.info["failure"] is None
        assert self.step_environment().first()  # a finished episode's next step starts another


class MotorModeFollowsTheDmEnvContract(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """Episodes that end by termination (a fall)."""

    def make_object_under_test(self):
        return A1TerrainDmEnv(action_mode="motor", seed=0, **SMALL)

    def make_action_sequence(self):
        for _ in range(120):
            yield limp(self.environment.action_spec())

    def test_a_fall_is_a_last_step_with_no_future(self):
        step = self.reset_environment()
        for _ in range(200):
            step = self.step_environment(limp(self.environment.action_spec()))
            if step.last():
                break
        assert step.last() and step.discount == 0.0
        assert self.environment.info["failure"]["kind"] == "fall"
        assert step.reward < -9.0  # the failure penalty (10) less a few millimetres of progress


def test_specs_match_the_gymnasium_spaces():
    env = A1TerrainDmEnv(**SMALL)
    obs, act = env.observation_spec(), env.action_spec()
    assert set(obs) == {"image", "proprio"}
    assert (obs["image"].shape, obs["image"].dtype) == ((6, 8, 3), np.uint8)
    assert (obs["image"].minimum, obs["image"].maximum) == (0, 255)
    assert type(obs["proprio"]) is dm_env.specs.Array and obs["proprio"].shape == (38,)
    np.testing.assert_array_equal(act.minimum, env.env.action_space.low)
    np.testing.assert_array_equal(act.maximum, env.env.action_space.high)
    motor = A1TerrainDmEnv(action_mode="motor", **SMALL).action_spec()
    assert sorted(motor) == ["dq_des", "kd", "kp", "q_des", "tau_ff"]
    assert float(motor["kp"].maximum) == 300.0


def test_dm_env_episode_is_the_gymnasium_episode():
    """Same seed, same actions: the same observations and rewards through either interface."""
    actions = [np.array([v, 0.0], np.float32) for v in (0.5, 0.8, 1.0)]
    gym_env = make_terrain_env(**SMALL)
    obs, _ = gym_env.reset(seed=3)
    gym_steps = [gym_env.step(a) for a in actions]
    dm = A1TerrainDmEnv(seed=3, **SMALL)
    first = dm.reset()
    np.testing.assert_array_equal(first.observation["proprio"], obs["proprio"])
    for (
        action,
        (g_obs, g_reward, *_),
    ) in zip(actions, gym_steps, strict=True):
        step = dm.step(action)
        assert step.mid() and step.reward == g_reward
        np.testing.assert_array_equal(step.observation["proprio"], g_obs["proprio"])


def test_env_and_options_together_are_refused():
    with pytest.raises(TypeError, match="either env or EnvConfig options"):
        A1TerrainDmEnv(make_terrain_env(**SMALL), trail="grass")
