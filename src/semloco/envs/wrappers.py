"""Wrappers around `A1TerrainEnv`."""

from __future__ import annotations

import gymnasium as gym


class RecoverFromFailures(gym.Wrapper):
    """Like the paper's real-robot experiments: after a failure the robot is put back on its
    feet where it failed and the episode goes on; failures are counted.

    ``info["failures"]`` is the count so far and ``info["failure_log"]`` the list of failure
    dicts; the failure step still carries the env's failure penalty and the failure's place,
    but its observation and ``odom_*`` keys are those of the robot standing again, which the
    next action is chosen from. After ``max_failures`` the failure terminates the episode as
    usual.
    """

    def __init__(self, env: gym.Env, max_failures: int = 50):
        super().__init__(env)
        self.max_failures = max_failures
        self.failures = 0
        self.failure_log: list[dict] = []

    def reset(self, **kwargs):
        self.failures = 0
        self.failure_log = []
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, "failures": 0, "failure_log": []}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated and info.get("failure") is not None:
            self.failures += 1
            self.failure_log.append(dict(info["failure"]))
            if self.failures <= self.max_failures:
                # the next action is chosen from the robot standing again, not from the fall
                obs, odometry = self.env.unwrapped.recover()
                info = {**info, **odometry}
                terminated = False
        return (
            obs,
            reward,
            terminated,
            truncated,
            {**info, "failures": self.failures, "failure_log": list(self.failure_log)},
        )
