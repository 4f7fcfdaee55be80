"""The env's failure records: every failure it judges keeps the last 2 s before it.

`SemlocoEnv` holds one `FailureRecords`. Its backend's `semloco.sim.forensics.TickRecorder`
(``backend.recorder``) fills a ring buffer every tick; when the env judges a failure, `keep`
turns the buffer into a `semloco.sim.forensics.FailureRecord` with the run's context (course,
terrain seed, catalogue digest, robot profile, reset seed, put-backs so far: what rebuilds the
world, `semloco.bench.replay`). ``env.failure_records`` lists them in the order of
``info["failure_log"]``; ``info["failure"]`` stays the JSON dict it was. A backend without a
recorder (a real robot, `UdpBackend`, or one whose ``recorder`` was set to None to switch
forensics off) keeps None in its place.

`collected_records` gathers every record kept inside a block, by any env: the benchmarks'
runner (`semloco.bench.runner.run_all`) stores a run's records beside it so, without the run
handing them back.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from semloco.sim.failures import Failure
from semloco.sim.forensics import FailureRecord, RecordContext, finite_or_none

_COLLECTING: list[list[FailureRecord]] = []
"""The lists `collected_records` blocks are filling (innermost last)."""


@contextmanager
def collected_records() -> Iterator[list[FailureRecord]]:
    """A list that receives every failure record any env keeps until the block ends."""
    bucket: list[FailureRecord] = []
    _COLLECTING.append(bucket)
    try:
        yield bucket
    finally:
        _COLLECTING.remove(bucket)


class FailureRecords:
    """The failure records of an episode (see the module docstring)."""

    def __init__(self) -> None:
        self.records: list[FailureRecord | None] = []
        self.reset_seed: int | None = None
        self.placed_t_s = 0.0
        self._context: RecordContext | None = None

    def reset(self, seed: int | None) -> None:
        """A new episode, its ``reset`` seed ``seed``."""
        self.records = []
        self.reset_seed = None if seed is None else int(seed)
        self.placed_t_s = 0.0

    def placed(self, t_s: float) -> None:
        """The robot was put back at episode time ``t_s``."""
        self.placed_t_s = float(t_s)

    def keep(self, failure: Failure, env) -> FailureRecord | None:
        """Record ``failure`` of ``env`` (a `SemlocoEnv`); the record, or None without a recorder."""
        recorder = getattr(env.backend, "recorder", None)
        if recorder is None:
            self.records.append(None)
            return None
        if self._context is None:
            self._context = static_context(env)
        context = dataclasses.replace(
            self._context,
            reset_seed=self.reset_seed,
            put_backs=len(self.records),
            placed_t_s=self.placed_t_s,
        )
        record = recorder.record(failure, context)
        self.records.append(record)
        for bucket in _COLLECTING:
            bucket.append(record)
        return record


def static_context(env) -> RecordContext:
    """What a simulated env's records share: its world, robot and controller settings."""
    from semloco.terrain.catalogue import catalogue_digest

    cfg, task, world = env.config, env.task, env.world
    segments: tuple[tuple[str, float, float], ...] = ()
    if hasattr(task, "field"):
        kind, spec = "field", task.field
        course = spec.name
    else:
        kind, spec = "trail", task.trail
        course = str(cfg.trail) if isinstance(cfg.trail, str | Path) else spec.name
        if not isinstance(cfg.trail, str | Path):  # the trail itself: kept to be rebuilt
            segments = tuple((s.terrain, float(s.length_m), float(s.slope_deg)) for s in spec.segments)
    classes = [world.catalogue[name] for name in spec.terrains()]
    ctrl = env.controller.config
    actuator = env.robot.config.actuator_model
    envelope = {
        "peak_torque_nm": actuator.peak_torque_nm,
        "braking_torque_nm": actuator.braking_torque_nm,
        "corner_speed_radps": finite_or_none(actuator.corner_speed_radps),
        "no_load_speed_radps": finite_or_none(actuator.no_load_speed_radps),
        "cap_nm": finite_or_none(env.robot.torque_limit_nm),
    }
    return RecordContext(
        task=kind,
        course=course,
        terrain_seed=int(cfg.terrain_seed),
        course_segments=segments,
        catalogue=None if cfg.catalogue_path is None else str(cfg.catalogue_path),
        catalogue_digest=catalogue_digest(classes),
        world_config=dataclasses.asdict(world.layout.config),
        model_path=None if cfg.model_path is None else str(cfg.model_path),
        profile=env.robot.config.profile_name,
        control_dt_s=env.timing.control_dt_s,
        friction_coef=ctrl.mpc.friction_coef,
        fz_min_n=ctrl.mpc.fz_min_n,
        fz_max_n=ctrl.mpc.fz_max_n,
        contact_force_n=ctrl.scheduler.contact_force_n,
        early_contact_after=ctrl.scheduler.early_contact_after,
        lost_contact_before=ctrl.scheduler.lost_contact_before,
        envelope=envelope,
    )
