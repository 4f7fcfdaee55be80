"""`A1TerrainDmEnv`: the trail env behind DeepMind's ``dm_env`` interface (dm_control, Acme).

The Gymnasium env stays the reference; this adapter only translates its API:

==========================  ===============================================================
Gymnasium                   ``dm_env``
==========================  ===============================================================
``reset()``                 ``reset()`` → ``TimeStep`` FIRST (reward and discount None)
``step()``, running         ``step()`` → MID, reward, discount 1
``terminated`` (a failure)  LAST, discount 0: the episode ended in a state with no future
``truncated`` (trail end,   LAST, discount 1: only the time ran out, the future still counts
``max_episode_s``)
``observation_space``       ``observation_spec()``: ``image`` `BoundedArray` (H, W, 3) uint8
                            in [0, 255], ``proprio`` `Array` (38,) float32
``action_space``            ``action_spec()``: the Box as a `BoundedArray` (``"motor"`` mode: a
                            dict of five)
``info``                    `A1TerrainDmEnv.info` (``dm_env.TimeStep`` has no place for it)
==========================  ===============================================================

As ``dm_env`` asks, ``step()`` on a fresh env or after a LAST step starts a new episode (the
action is ignored) and returns its FIRST step. The ``seed`` given at construction seeds the
first episode; later episodes continue that seed's generator, so a run of episodes repeats.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np
from dm_env import specs
from gymnasium import spaces

from semloco.envs.env import SemlocoEnv
from semloco.envs.factory import make_terrain_env


def spec_of(space: spaces.Space, name: str) -> Any:
    """The ``dm_env`` spec of a Gymnasium ``Box`` (or a ``Dict`` of them), named ``name``.

    A ``Box`` with finite bounds becomes a `BoundedArray`, one without bounds an `Array`.
    """
    if isinstance(space, spaces.Dict):
        return {key: spec_of(sub, key) for key, sub in space.spaces.items()}
    if not isinstance(space, spaces.Box):
        raise TypeError(f"{name}: only Box and Dict spaces have a dm_env spec, got {type(space).__name__}")
    if np.isfinite(space.low).all() and np.isfinite(space.high).all():
        low, high = _scalar_if_uniform(space.low), _scalar_if_uniform(space.high)
        return specs.BoundedArray(space.shape, space.dtype, low, high, name=name)
    if np.isfinite(space.low).any() or np.isfinite(space.high).any():
        raise ValueError(f"{name}: a Box bounded on some sides only has no dm_env spec")
    return specs.Array(space.shape, space.dtype, name=name)


def _scalar_if_uniform(bound: np.ndarray):
    # an image's bounds as 0 and 255, not as two (H, W, 3) arrays
    return bound.flat[0] if (bound == bound.flat[0]).all() else bound


class A1TerrainDmEnv(dm_env.Environment):
    """The trail env as a ``dm_env.Environment`` (see the module docstring for the mapping).

    Parameters
    ----------
    env : the env to wrap (default: one built from ``options``); closing the adapter closes it.
    seed : seeds the first episode's robot noise (``SemlocoEnv.reset(seed=...)``).
    **options : `EnvConfig` fields by name (``trail=``, ``camera=``, ...), when ``env`` is None.
    """

    def __init__(self, env: SemlocoEnv | None = None, *, seed: int | None = None, **options):
        if env is not None and options:
            raise TypeError(f"pass either env or EnvConfig options, not both (got {sorted(options)})")
        self.env = env if env is not None else make_terrain_env(**options)
        self._seed = seed
        self._needs_reset = True
        self._info: dict = {}
        self._observation_spec = spec_of(self.env.observation_space, "observation")
        self._action_spec = spec_of(self.env.action_space, "action")

    @property
    def info(self) -> dict:
        """The wrapped env's ``info`` from the last ``reset`` or ``step`` (empty before either)."""
        return self._info

    def reset(self) -> dm_env.TimeStep:
        """Start an episode: the FIRST ``TimeStep``."""
        observation, self._info = self.env.reset(seed=self._seed)
        self._seed = None  # later episodes go on with the generator this seed started
        self._needs_reset = False
        return dm_env.restart(observation)

    def step(self, action) -> dm_env.TimeStep:
        """One env step (MID or LAST); on a fresh env or after LAST, `reset` instead."""
        if self._needs_reset:
            return self.reset()
        observation, reward, terminated, truncated, self._info = self.env.step(action)
        if terminated:
            self._needs_reset = True
            return dm_env.termination(reward, observation)
        if truncated:
            self._needs_reset = True
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    def observation_spec(self) -> dict:
        """``image`` (H, W, 3) uint8 in [0, 255] and ``proprio`` (38,) float32."""
        return self._observation_spec

    def action_spec(self):
        """The action space as ``dm_env`` specs (``"speed"``: (2,) float32 in [0, −1]…[2, 1])."""
        return self._action_spec

    def close(self) -> None:
        self.env.close()
