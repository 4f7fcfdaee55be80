"""The skill-policy protocol: what any policy, the user's own included, is given and returns.

A policy is an object with::

    __call__(obs, info) -> action     # required
    needs_image: bool                 # optional, default True
    image_size: (width, height)       # optional, default the env camera's (424, 240)
    privileged: bool                  # optional, default False
    reset() / reset(env)              # optional: after each env.reset
    describe() -> dict                # optional: what tables call it, what it was built from

Once per skill period (``EnvTiming.skill_dt_s``, 1/3 s) it is called with

- ``obs``: the env's observation, ``obs["proprio"]`` (the robot's sensors, float32) and,
  when it ``needs_image``, ``obs["image"]`` (``(height, width, 3)`` uint8 from the front
  camera at its ``image_size``; without, a black frame);
- ``info``: what the robot itself knows, its odometry (``odom_x_m``, ``odom_y_m``,
  ``odom_heading_rad``) and ``time_s`` among it. A policy that is not privileged never sees
  the simulator's ground truth: `UserPolicy` drops every key of the env's
  `SemlocoEnv.privileged_info_keys` (``x_m``, ``terrain``, the failure verdicts…) before the
  call. One that declares ``privileged = True`` gets the whole ``info``, and every report
  marks it privileged.

It returns the ``"skill"`` action ``[speed_mps, yaw_rate_radps, stepping_frequency_hz,
swing_height_m, base_height_m]`` (5 finite numbers; `semloco.policies.skill_action` builds it
from a `Skill`, `semloco.policies.steer` gives the shared steering back to the trail's centre
line, and `semloco.control.gait.GaitSelector` the paper's gait for a speed).

Seeding: a factory that takes ``seed`` gets the run's seed (`semloco.policies.plugins`); a
policy draws only from generators it seeds so. ``reset`` is called after every ``env.reset``;
a privileged policy's ``reset`` may take the env (``reset(env)``), any other's takes nothing.

`SkillPolicy` subclasses (the built-in policies) follow the protocol already; `as_policy`
wraps any other object that does in a `UserPolicy`.
"""

from __future__ import annotations

import inspect
from typing import Any, ClassVar

import numpy as np

from semloco.control.gait import GaitSelector
from semloco.envs.env import PRIVILEGED_INFO_KEYS
from semloco.policies.registry import PolicyInfo
from semloco.policies.skills import DEFAULT_IMAGE_SIZE, SkillPolicy

ACTION_SIZE = 5
"""Entries of a ``"skill"`` action."""


class UserPolicy(SkillPolicy):
    """A user's policy object (the protocol of the module docstring) as the benchmarks run it.

    It reads ``needs_image``, ``image_size`` and ``privileged`` from the object, hands a
    policy that is not privileged only the robot's own ``info`` keys, and refuses an action
    that is not 5 finite numbers, naming the policy.

    Parameters
    ----------
    inner : the user's object.
    name : its name in tables (its spec, for one built from a plug-in spec).
    """

    kind: ClassVar[str] = "user"

    def __init__(self, inner: Any, name: str):
        if not callable(inner):
            kind = type(inner).__name__
            raise ValueError(f"policy {name!r}: an object of type {kind} is no policy(obs, info) callable")
        super().__init__(name, GaitSelector())
        self.inner = inner
        self._hidden_keys: tuple[str, ...] = PRIVILEGED_INFO_KEYS

    @property
    def needs_image(self) -> bool:  # type: ignore[override]  (the user's object decides)
        return bool(getattr(self.inner, "needs_image", True))

    @property
    def privileged(self) -> bool:  # type: ignore[override]
        return bool(getattr(self.inner, "privileged", False))

    @property
    def image_size(self) -> tuple[int, int]:
        size = getattr(self.inner, "image_size", None)
        return DEFAULT_IMAGE_SIZE if size is None else (int(size[0]), int(size[1]))

    def describe(self) -> dict[str, Any]:
        """`SkillPolicy.describe`, with any further keys of the object's own ``describe()``."""
        described = super().describe()
        own = getattr(self.inner, "describe", None)
        if callable(own):
            described = {**dict(own()), **described}
        return described

    def reset(self, env) -> None:
        base = getattr(env, "unwrapped", env)
        self._hidden_keys = tuple(getattr(base, "privileged_info_keys", PRIVILEGED_INFO_KEYS))
        reset = getattr(self.inner, "reset", None)
        if not callable(reset):
            return
        takes_env = len(inspect.signature(reset).parameters) > 0
        if takes_env and not self.privileged:
            raise ValueError(
                f"policy {self.name!r}: reset(env) would hand the simulator to a policy that is not "
                "privileged; define reset() without arguments, or declare privileged = True"
            )
        reset(env) if takes_env else reset()

    def speed_of(self, obs: dict, info: dict) -> float:
        return float(self(obs, info)[0])

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        seen = info if self.privileged else {k: v for k, v in info.items() if k not in self._hidden_keys}
        action = np.asarray(self.inner(obs, seen), dtype=np.float32)
        if action.shape != (ACTION_SIZE,) or not np.all(np.isfinite(action)):
            raise ValueError(
                f"policy {self.name!r} returned {action.tolist()!r}: a skill action is {ACTION_SIZE} finite "
                "numbers [speed_mps, yaw_rate_radps, stepping_frequency_hz, swing_height_m, base_height_m]"
            )
        return action


def policy_name(policy: Any) -> str:
    """What tables call a policy object: its `SkillPolicy.describe` spec, else its ``name``,
    else its class's name."""
    describe = getattr(policy, "describe", None)
    if callable(describe):
        spec = dict(describe()).get("spec")
        if spec:
            return str(spec)
    return str(getattr(policy, "name", None) or type(policy).__name__)


def as_policy(policy: Any) -> SkillPolicy:
    """``policy`` as the benchmarks run it: a `SkillPolicy` as it is, any other object of the
    protocol in a `UserPolicy` (described as kind ``"user"``)."""
    if isinstance(policy, SkillPolicy):
        return policy
    wrapped = UserPolicy(policy, policy_name(policy))
    wrapped.origin = PolicyInfo(spec=wrapped.name, kind="user", privileged=wrapped.privileged)
    return wrapped
