"""Skill policies: what chooses the robot's (speed, yaw rate, gait) once per skill period.

A policy is called as ``policy(obs, info) -> action`` with the env's observation and last
``info`` and returns a ``"skill"``-mode action ``[speed_mps, yaw_rate_rps, SF_hz, SH_m, BH_m]``
for the env built with ``action_mode="skill"``. Every policy steers back to the trail's centre line
the same way (as the paper's operator did), from the robot's own estimate: the odometry
``info["odom_y_m"]`` and ``info["odom_heading_rad"]`` (integrated estimated velocity and the
IMU's yaw, `semloco.envs.odometry`), which the env gives on the robot too, never the
simulator's true ``y_m``. Only the speed and gait choices differ:

==================  ===============================  =====================================
name                speed                            gait (SF, SH, BH)
==================  ===============================  =====================================
fixed-slow/-mean/   0.5 / 0.8 / 1.0 / 1.5 m/s         `GaitSelector` at that speed
-medium/-fast
speed-only:CKPT     learned from the camera          fixed: the selector's 1.0 m/s gait
gait-only:CKPT      0.8 m/s                          selector at the learned speed
learned:CKPT        learned (Fully-Adaptive)         selector at the learned speed
oracle              privileged class ahead's         selector
                    ``max_safe_speed_mps``
demonstrator        the scripted demonstrator        selector
==================  ===============================  =====================================

On a field (``semloco/A1Field-v0``) the policies of `semloco.policies.navigation` also
steer: ``straight-to-goal:CKPT`` (learned speed, heading for the goal), ``navigator:CKPT``
(`SpeedMapNavigator`, steering by the learned speed map), the privileged ``field-planner``
(A* over the true field; ``field-planner:SWEEP_JSON`` walks each class at the safe speed of a
sweep that made the fastest progress, `semloco.policies.planner`) and ``planner-route:CKPT``
(the planner's privileged route at the learned speed: what the navigator's route choice is
measured against).

*Privileged* (ground truth a real robot lacks) are only the speed choices of the oracle (the
true class ahead) and the demonstrator (the true class at the true ``x_m``), and on a field the
two planners' routes; the other policies read neither ``x_m``/``y_m`` nor any other privileged
key of the env's ``info``.

`make_policy` builds one from such a name through the policy registry
(`semloco.policies.registry`: each name with its factory, whether it is privileged, its row of
the paper's Table 1 and its name in tables; the built-in ones in `semloco.policies.builtin`);
`policy_info` says what a name stands for without building it. `from_callable` wraps a user's
``image -> speed`` or ``obs -> Skill`` function.

A user's own policy is any object of the protocol in `semloco.policies.protocol` (``policy(obs,
info) -> action``, with optional ``needs_image``, ``image_size``, ``privileged``, ``reset``):
the benchmarks take it as an object from Python, or by the spec
``module.path:factory[?key=value&…]`` (`semloco.policies.plugins`) on the command line.

Each policy describes itself: whether it reads the camera (`SkillPolicy.needs_image`: the
fixed, oracle and demonstrator policies do not, so the benchmarks build their env with
``camera=False`` and skip the frame; their ``image`` is then black, and the physics does not
depend on rendering), the frame size it wants (`SkillPolicy.image_size`), whether it is
privileged (`SkillPolicy.privileged`) and all of that with its spec (`SkillPolicy.describe`).
"""

from __future__ import annotations

from semloco.policies import builtin as _builtin  # noqa: F401  (registers the built-in kinds)
from semloco.policies.protocol import UserPolicy, as_policy
from semloco.policies.registry import (
    REGISTRY,
    PolicyArgument,
    PolicyInfo,
    PolicyKind,
    PolicyRegistry,
    PolicyRequest,
)
from semloco.policies.skills import (
    DEFAULT_IMAGE_SIZE,
    CallableSkill,
    CallableSpeed,
    Demonstrator,
    FixedSpeed,
    LearnedSpeed,
    Oracle,
    SkillPolicy,
    from_callable,
    skill_action,
    steer,
    steer_to_centre_line,
)


def make_policy(spec: str, seed: int = 0, device: str = "cpu") -> SkillPolicy:
    """A policy from its name: ``fixed-slow``…``fixed-fast``, ``fixed:SPEED``, ``oracle``,
    ``demonstrator``, or ``learned:CKPT`` / ``fully-adaptive:CKPT`` / ``speed-only:CKPT`` /
    ``gait-only:CKPT`` (a speed-policy checkpoint); on a field also ``straight-to-goal:CKPT``,
    ``navigator:CKPT``, ``planner-route:CKPT``, ``field-planner`` and
    ``field-planner:SWEEP_JSON``.

    Parameters
    ----------
    spec : the policy's name (`REGISTRY`'s kinds, `PolicyRegistry.usages`).
    seed : seeds the policy's own draws (the demonstrator's).
    device : torch device of a learned policy's networks.

    Raises
    ------
    ValueError
        An unknown name (the message lists the known ones), a missing or needless argument
        after ``:``, or a checkpoint or sweep report that cannot be read: checkpoints and sweep
        reports are read here, so a bad one fails before any walking.
    """
    return REGISTRY.build(spec, seed=seed, device=device)


def policy_info(spec: str) -> PolicyInfo:
    """What ``spec`` names, without building the policy or reading its files (whether it is
    privileged, its paper row, its table name, its file's digest); errors as `make_policy`'s
    for the name."""
    return REGISTRY.info(spec)


def display_name(spec: str) -> str:
    """``spec`` for tables and figures (``learned:/long/path/policy.pt`` → ``learned:policy.pt``);
    a spec no kind names (a stored result of another version) as it is written."""
    try:
        return REGISTRY.info(spec).display_name
    except ValueError:
        return spec


__all__ = [
    "DEFAULT_IMAGE_SIZE",
    "REGISTRY",
    "CallableSkill",
    "CallableSpeed",
    "Demonstrator",
    "FixedSpeed",
    "LearnedSpeed",
    "Oracle",
    "PolicyArgument",
    "PolicyInfo",
    "PolicyKind",
    "PolicyRegistry",
    "PolicyRequest",
    "SkillPolicy",
    "UserPolicy",
    "as_policy",
    "display_name",
    "from_callable",
    "make_policy",
    "policy_info",
    "skill_action",
    "steer",
    "steer_to_centre_line",
]
