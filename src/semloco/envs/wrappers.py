"""Wrappers around the env."""

from __future__ import annotations

import gymnasium as gym

from semloco.envs.judge import FailureLog


class RecoverFromFailures(gym.Wrapper):
    """Like the paper's real-robot experiments on a trail: after a failure the robot is put back
    on its feet where it failed (`SemlocoEnv.recover`, the task's put-back rule) and the
    episode goes on; failures are counted.

    ``info["failures"]`` is the count so far and ``info["failure_log"]`` the list of failure
    dicts; the failure step still carries the env's failure penalty and the failure's place
    (``x_m``, ``y_m``, ``terrain``), but its observation and ``odom_*`` keys are those of the
    robot standing again, which the next action is chosen from. After ``max_failures`` the
    failure terminates the episode as usual. (A field env puts failures back itself, within
    the step: do not wrap it.)
    """

    def __init__(self, env: gym.Env, max_failures: int = 50):
        super().__init__(env)
        self.log = FailureLog(max_failures)
        self.max_failures = self.log.max_failures

    @property
    def failures(self) -> int:
        return len(self.log.failures)

    def reset(self, **kwargs):
        self.log.reset()
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, **self.log.info()}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated and info.get("failure") is not None and self.log.record(info["failure"]):
            # the next action is chosen from the robot standing again, not from the fall
            obs, odometry = self.env.unwrapped.recover()
            info = {**info, **odometry}
            terminated = False
        return obs, reward, terminated, truncated, {**info, **self.log.info()}
