"""The built-in policy kinds, registered on `semloco.policies.registry.REGISTRY`.

Checkpoints and sweep reports are read by the factories, so a bad one fails when the policy
is built (before any walking); the camera policies' modules load only then.
"""

from __future__ import annotations

from pathlib import Path

from semloco.config import settings_digest
from semloco.control.gait import GaitSelector
from semloco.demos.demonstrator import DemonstratorConfig
from semloco.policies.plugins import PLUGIN_USAGE, resolve_plugin
from semloco.policies.registry import REGISTRY, PolicyArgument, PolicyKind, PolicyRequest
from semloco.policies.skills import Demonstrator, FixedSpeed, LearnedSpeed, Oracle, SkillPolicy

FIXED_SPEEDS_MPS = {"fixed-slow": 0.5, "fixed-mean": 0.8, "fixed-medium": 1.0, "fixed-fast": 1.5}
"""The paper's four fixed skills (m/s)."""

CHECKPOINT = PolicyArgument("CKPT", "the checkpoint path", is_file=True)
SWEEP = PolicyArgument("SWEEP_JSON", "a safe-speed sweep report (sweep.json)", is_file=True, optional=True)
SPEED = PolicyArgument("SPEED", "a speed in m/s")


def _fixed_named(request: PolicyRequest) -> SkillPolicy:
    return FixedSpeed(request.spec, FIXED_SPEEDS_MPS[request.kind])


def _fixed(request: PolicyRequest) -> SkillPolicy:
    try:
        speed = float(request.argument)
    except ValueError:
        raise ValueError(
            f"policy {request.spec!r}: fixed:SPEED needs a number, got {request.argument!r}"
        ) from None
    if not 0.0 < speed <= 2.0:
        raise ValueError(f"policy {request.spec!r}: speed must be within (0, 2] m/s")
    return FixedSpeed(request.spec, speed)


def _oracle(request: PolicyRequest) -> SkillPolicy:
    return Oracle(request.spec, GaitSelector())


def _demonstrator(request: PolicyRequest) -> SkillPolicy:
    return Demonstrator(request.spec, DemonstratorConfig(), seed=request.seed)


def _demonstrator_digest(spec: str) -> str:
    # its settings key its stored runs, as a checkpoint keys a learned policy's
    return settings_digest(DemonstratorConfig())


def _speed_model(request: PolicyRequest):
    from semloco.perception.policy import SpeedPolicy

    return SpeedPolicy.from_checkpoint(Path(request.argument), device=request.device)


def _learned(request: PolicyRequest) -> SkillPolicy:
    return LearnedSpeed(request.spec, _speed_model(request), request.kind)


def _straight_to_goal(request: PolicyRequest) -> SkillPolicy:
    from semloco.policies.navigation import StraightToGoal

    return StraightToGoal(request.spec, _speed_model(request))


def _navigator(request: PolicyRequest) -> SkillPolicy:
    from semloco.policies.navigation import SpeedMapNavigator

    return SpeedMapNavigator(request.spec, _speed_model(request))


def _planner_route(request: PolicyRequest) -> SkillPolicy:
    from semloco.policies.planner import PlannerRoute

    return PlannerRoute(request.spec, _speed_model(request))


def _field_planner(request: PolicyRequest) -> SkillPolicy:
    from semloco.policies.planner import FieldPlanner, class_speeds_from_sweep

    if request.argument is None:
        return FieldPlanner(request.spec, GaitSelector())
    return FieldPlanner(request.spec, GaitSelector(), speeds_mps=class_speeds_from_sweep(request.argument))


def _learned_kind(name: str, summary: str, paper_key: str) -> PolicyKind:
    return PolicyKind(name, _learned, summary, CHECKPOINT, paper_key=paper_key)


def _register() -> None:
    for name, speed in FIXED_SPEEDS_MPS.items():
        REGISTRY.register(
            PolicyKind(name, _fixed_named, f"{speed:g} m/s, gait from the selector", paper_key=name)
        )
    kinds = [
        PolicyKind("fixed", _fixed, "a fixed speed in (0, 2] m/s, gait from the selector", SPEED),
        PolicyKind("oracle", _oracle, "the true safe speed of the class ahead", privileged=True),
        PolicyKind(
            "demonstrator",
            _demonstrator,
            "the scripted demonstrator",
            privileged=True,
            paper_key="demonstrator",
            digest_of=_demonstrator_digest,
        ),
        _learned_kind("learned", "learned speed and gait (Fully-Adaptive)", "learned"),
        _learned_kind("fully-adaptive", "the same as learned", "learned"),
        _learned_kind("speed-only", "learned speed, the 1.0 m/s gait", "speed-only"),
        _learned_kind("gait-only", "0.8 m/s, the learned speed's gait", "gait-only"),
        PolicyKind("straight-to-goal", _straight_to_goal, "learned speed, heading for the goal", CHECKPOINT),
        PolicyKind("navigator", _navigator, "steers by the learned speed map", CHECKPOINT),
        PolicyKind(
            "planner-route", _planner_route, "the planner's route, learned speed", CHECKPOINT, privileged=True
        ),
        PolicyKind("field-planner", _field_planner, "A* over the true field", SWEEP, privileged=True),
    ]
    for kind in kinds:
        REGISTRY.register(kind)


_register()

REGISTRY.add_resolver(resolve_plugin, (PLUGIN_USAGE,))
