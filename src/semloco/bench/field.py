"""``semloco bench field``: reaching a goal across a field of terrains, policy by policy.

Each policy walks each field (``envs/fields``, none of them seen by the demonstrations or the
calibration) on ``repeats`` evaluation seeds (`semloco.terrain.seeds.EVALUATION`) in
``semloco/A1Field-v0`` (`semloco.envs.make_field_env`), which puts the robot back after each failure up to
``max_failures``. A run reports the time to the goal, the failures (one rule for every
policy), the true path's length and the motor energy. The runs go through
`semloco.bench.runner.run_specs` like every benchmark: local workers or Ray, stored in
``out/runs/`` and reused on a resume. The report (``out/field.{json,md}``) has one row per
field and policy, and ``out/field.png`` draws every run's path over each field's map.

The policies to compare (`semloco.policies.navigation`): ``straight-to-goal:CKPT`` (the
learned speed, heading straight for the goal), ``navigator:CKPT`` (`SpeedMapNavigator`),
``field-planner`` (privileged A* over the true per-class time cost, the upper bound;
``field-planner:SWEEP_JSON`` with each class's speed of fastest progress in a safe-speed sweep)
and ``planner-route:CKPT`` (the planner's privileged route at the learned speed, which parts
the planner's lead into route and speed).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semloco.bench.field_results import FieldReport, FieldResult, FieldSummary
from semloco.bench.policy_specs import PolicyChoice, policy_choices
from semloco.bench.report import (
    looks_note,
    looks_suffix,
    markdown_table,
    profile_note,
    profile_suffix,
    write_report,
)
from semloco.bench.runner import KEYED_OFF_DEFAULT, NOT_KEYED, controller_for_runs, run_specs, spec_fields
from semloco.envs.looks import looks_key, looks_of_key
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.failures import Failure
from semloco.terrain.seeds import EVALUATION

if TYPE_CHECKING:
    from semloco.control import ControllerConfig

FIELDS = (
    "road_around_deep_grass",
    "road_beside_rock",
    "asphalt_beside_rock",
    "rock_patches_dirt",
    "open_meadow",
)
"""The default fields: four with a faster way round (on ``asphalt_beside_rock`` it lies at the
edge of what the camera sees from the start), one (``open_meadow``) without."""


@dataclass(frozen=True)
class FieldRun:
    """One walk of the field benchmark; its fields are its stored key (the controller settings
    by their digest, `semloco.bench.runner.spec_fields`)."""

    policy: str
    field: str
    seed: int
    physics: str = ""  # digest of the field's classes and layout: other physics is walked again
    checkpoint: str = ""  # digest of the policy's checkpoint file, if it has one
    terrain_seed: int | None = None  # None: the evaluation range's seed of ``seed``
    profile: str = DEFAULT_PROFILE
    controller: ControllerConfig | None = None  # None: the env's default (`controller_for_runs`)
    # a policy object handed in from Python (keyed by ``policy``, its name, and ``checkpoint``)
    instance: Any = field(default=None, compare=False, repr=False, metadata={NOT_KEYED: True})
    # the camera's range of looks, as `semloco.envs.looks.looks_key` (its name and the ranges' digest)
    looks: str = field(default="plain", metadata={KEYED_OFF_DEFAULT: True})

    def __post_init__(self):
        if self.terrain_seed is None:
            object.__setattr__(self, "terrain_seed", EVALUATION.seed(self.seed))
        object.__setattr__(self, "controller", controller_for_runs(self.controller))

    @property
    def slug(self) -> str:
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", self.policy.replace("/", "_"))[-80:]
        suffix = profile_suffix(self.profile) + looks_suffix(self.looks)
        return f"{name}-{Path(self.field).stem}{suffix}-seed{self.seed}"


def field_digest(field_name: str) -> str:
    """Digest of a field's layout, of its classes (safe speeds included) and of what its feet
    stand on (`contact_tag`: nothing for the height field, the fields' default)."""
    import hashlib

    from semloco.terrain import load_catalogue
    from semloco.terrain.catalogue import catalogue_digest
    from semloco.terrain.field import load_field
    from semloco.terrain.foot_ground import DEFAULT_FIELD_FOOT_CONTACT, contact_tag

    catalogue = load_catalogue()
    spec = load_field(field_name, catalogue)
    layout = repr(
        (spec.cells, spec.cell_m, spec.start_xy_m, spec.start_heading_rad, spec.goal_xy_m, spec.goal_radius_m)
    )
    layout = hashlib.sha256(layout.encode()).hexdigest()
    classes = catalogue_digest([catalogue[n] for n in spec.terrains()])
    return f"{layout[:12]}-{classes}{contact_tag(DEFAULT_FIELD_FOOT_CONTACT)}"


def run_one(run: FieldRun, max_failures: int = 10, max_episode_s: float | None = None) -> FieldResult:
    """Walk ``run.field`` with ``run.policy`` to its goal; the run's result."""
    from semloco.envs import make_field_env

    policy = PolicyChoice(run.policy, run.checkpoint, run.instance).build(run.seed)
    env = make_field_env(
        field=run.field,
        max_failures=max_failures,
        action_mode="skill",
        terrain_seed=run.terrain_seed,
        camera=policy.needs_image,
        image_size=policy.image_size,
        max_episode_s=max_episode_s,
        profile=run.profile,
        controller_config=run.controller,
        looks=looks_of_key(run.looks),
    )
    t0 = time.perf_counter()
    try:
        obs, info = env.reset(seed=run.seed)
        policy.reset(env)
        xs, ys, energy, done = [info["x_m"]], [info["y_m"]], 0.0, False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs, info))
            xs.append(info["x_m"])
            ys.append(info["y_m"])
            energy += info["energy_j"]
            done = terminated or truncated
        spec = env.task.field
    finally:
        env.close()
    return FieldResult(
        field=run.field,
        policy=run.policy,
        seed=run.seed,
        terrain_seed=int(run.terrain_seed),
        profile=run.profile,
        controller=spec_fields(run)["controller"],
        reached=bool(info["goal_reached"]),
        time_s=round(float(info["time_s"]), 3),
        failures=int(info["failures"]),
        failure_log=tuple(Failure.from_json(f) for f in info["failure_log"]),
        path_length_m=round(float(info["path_length_m"]), 3),
        straight_m=round(math.dist(spec.start_xy_m, spec.goal_xy_m), 3),
        energy_j=round(energy, 1),
        path_x_m=tuple(round(float(x), 2) for x in xs),
        path_y_m=tuple(round(float(y), 2) for y in ys),
        wall_s=round(time.perf_counter() - t0, 1),
    )


def summarize(results: Sequence[FieldResult]) -> tuple[FieldSummary, ...]:
    """One row per field and policy, in the order of first appearance."""
    rows = []
    for key in dict.fromkeys((r.field, r.policy) for r in results):
        rs = [r for r in results if (r.field, r.policy) == key]
        times = np.array([r.time_s for r in rs if r.reached])
        kinds: dict[str, int] = {}
        for r in rs:
            for f in r.failure_log:
                kinds[f.kind] = kinds.get(f.kind, 0) + 1
        rows.append(
            FieldSummary(
                field=key[0],
                policy=key[1],
                runs=len(rs),
                reached=len(times),
                time_s_mean=round(float(times.mean()), 2) if len(times) else None,
                time_s_std=round(float(times.std()), 2) if len(times) else None,
                failures_per_run=tuple(r.failures for r in rs),
                failures_total=sum(r.failures for r in rs),
                path_length_m_mean=round(float(np.mean([r.path_length_m for r in rs])), 2),
                energy_kj_mean=round(float(np.mean([r.energy_j for r in rs])) / 1e3, 3),
                failure_kinds=kinds,
            )
        )
    return tuple(rows)


def field_runs(choices, fields, repeats: int, profile: str, controller_config, looks: str) -> list[FieldRun]:
    """Every field × policy (`PolicyChoice`) × ``repeats`` seeds as run specs, with the digests
    they are stored by (the field's physics, the checkpoint, the controller, the looks)."""
    physics = {f: field_digest(f) for f in fields}
    controller = controller_for_runs(controller_config)
    key = looks_key(looks)
    return [
        FieldRun(
            c.name,
            f,
            seed,
            physics[f],
            c.digest,
            profile=profile,
            controller=controller,
            instance=c.instance,
            looks=key,
        )
        for f in fields
        for c in choices
        for seed in range(repeats)
    ]


def run_field_bench(
    policies: Sequence[str | Any],
    fields: Sequence[str] = FIELDS,
    repeats: int = 3,
    workers: int = 1,
    out: Path | str | None = None,
    progress=None,
    max_failures: int = 10,
    max_episode_s: float | None = None,
    ray_address: str | None = None,
    profile: str = DEFAULT_PROFILE,
    controller_config: ControllerConfig | None = None,
    inline: bool | None = None,
    looks: str = "plain",
) -> FieldReport:
    """Every policy × field × ``repeats`` seeds; with ``out``, runs stored in ``out/runs/``
    (resume) and the report and paths figure written there. Fields, policies and the profile
    are checked before any walking. ``controller_config``: the controller's settings (None:
    the env's defaults); they, the profile, the field's physics and the policy's checkpoint
    are part of every stored run's key. ``policies`` (specs or policy objects), ``inline`` and
    ``looks`` (the camera's range of looks, also keyed) as in `semloco.bench.trail.run_trail_bench`."""
    from semloco.terrain.field import load_field

    if repeats < 1 or workers < 1:
        raise ValueError(f"repeats and workers must be ≥ 1, got {repeats}, {workers}")
    if not fields or not policies:
        raise ValueError("give at least one field and one policy")
    for name in fields:
        load_field(name)  # an unknown field fails here
    robot_profile(profile)
    inline = workers == 1 if inline is None else inline
    # an unknown name, a bad checkpoint or an object that cannot travel fails here
    choices = policy_choices(policies, check=True, picklable=not inline or ray_address is not None)
    specs = field_runs(choices, fields, repeats, profile, controller_config, looks)
    runs = run_specs(
        run_one,
        specs,
        FieldResult,
        args=(max_failures, max_episode_s),
        workers=workers,
        run_dir=Path(out) / "runs" if out is not None else None,
        ray_address=ray_address,
        progress=progress,
        inline=inline,
    )
    report = FieldReport(
        profile=profile,
        looks=None if looks == "plain" else looks,
        repeats=repeats,
        fields=tuple(fields),
        policies=tuple(c.name for c in choices),
        wall_s=round(runs.wall_s, 1),
        summary=summarize(runs.results),
        runs=runs.results,
    )
    if out is not None:
        from semloco.bench.figures.fields import field_paths_figure
        from semloco.policies import display_name

        specs_by_name = {f: load_field(f) for f in fields}
        write_report(
            Path(out),
            "field",
            report.to_json(),
            markdown=format_field(report),
            picture=field_paths_figure(report, specs_by_name, label=display_name),
        )
    return report


def format_field(report: FieldReport) -> str:
    """The report's Markdown: one row per field and policy."""
    from semloco.policies import display_name

    def time_cell(row: FieldSummary) -> str:
        if row.time_s_mean is None:
            return "∞ (not reached)"
        miss = "" if row.reached == row.runs else f" ({row.runs - row.reached} not reached)"
        return f"{row.time_s_mean:.1f} ± {row.time_s_std:.1f}{miss}"

    table = markdown_table(
        ["field", "policy", "time to goal (s)", "failures per seed", "kinds", "path (m)", "energy (kJ)"],
        [
            [
                r.field,
                display_name(r.policy),
                time_cell(r),
                ", ".join(str(n) for n in r.failures_per_run),
                ", ".join(f"{n} {k}" for k, n in r.failure_kinds.items()) or "—",
                f"{r.path_length_m_mean:.1f}",
                f"{r.energy_kj_mean:.2f}",
            ]
            for r in report.summary
        ],
    )
    head = (
        f"Fields{profile_note(report.profile)}{looks_note(report.looks)}, "
        f"{report.repeats} seed(s) of the evaluation range "
        "per field and policy; time to goal over the runs that reached it."
    )
    return f"{head}\n\n{table}\n"
