"""``semloco bench trail``: skill policies walk a trail; traversal time, failures, speeds, energy.

Each run is one policy on one trail instance. A run's ``seed`` ``k`` picks the terrain instance
(terrain seed ``EVALUATION.seed(k)`` = 2 000 000 000 + k, from the evaluation range of
`semloco.terrain.seeds`, which no demonstration walks: bumps, texture images and the variant
each segment shows; the run stores it as ``terrain_seed``), seeds ``env.reset`` (the robot's
random stream: its sensor noise, none on a noise-free robot) and the demonstrator policy's
draws. Every policy steers from the robot's odometry (`semloco.policies`); the run is judged
by the simulator's ground truth (``x_m``, ``time_s``, failures). As in the paper's
experiments, a failed robot is put back on its feet where it failed and goes on
(`RecoverFromFailures`); a run reports its traversal
time, its failures (with where and why), its mean speed over each terrain class, and the motor
work Σ|τ·q̇|·dt. Runs are independent: ``workers`` runs them in local processes, and a
finished run's JSON in ``out/runs/`` is reused, so an interrupted benchmark resumes; results
do not depend on the number of workers. A stored run is reused only for the same policy (and
the same contents of its checkpoint), trail physics, robot profile, steering, failure rule and
controller settings (`TrailRun`). Its tables and figure: `semloco.bench.trail_report`.
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semloco.bench.policy_specs import PolicyChoice, policy_choices
from semloco.bench.report import looks_suffix, profile_suffix
from semloco.bench.results import TrailPath, TrailReport, TrailResult
from semloco.bench.runner import (
    KEYED_OFF_DEFAULT,
    NOT_KEYED,
    controller_for_runs,
    physics_digest,
    run_specs,
    spec_fields,
)
from semloco.bench.steering import STEERING, operator_steers
from semloco.bench.trail_report import summarize, write_trail_report
from semloco.envs.looks import looks_key, looks_of_key
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.failures import Failure
from semloco.terrain.seeds import EVALUATION

if TYPE_CHECKING:
    from semloco.control import ControllerConfig


@dataclass(frozen=True)
class TrailRun:
    """One run of the trail benchmark; its fields are its stored key (`spec_fields`)."""

    policy: str
    trail: str
    seed: int
    physics: str = ""  # digest of the trail's terrain classes (incl. their safe speeds)
    checkpoint: str = ""  # digest of the policy's checkpoint file, if it has one
    terrain_seed: int | None = None  # None: the evaluation range's seed of ``seed``
    profile: str = DEFAULT_PROFILE  # the simulated robot (`semloco.robot.profiles`)
    steering: str = "operator"  # who steers (`STEERING`)
    controller: ControllerConfig | None = None  # None: the env's default (`controller_for_runs`)
    # a policy object handed in from Python (keyed by ``policy``, its name, and ``checkpoint``)
    instance: Any = field(default=None, compare=False, repr=False, metadata={NOT_KEYED: True})
    # the camera's range of looks, as `semloco.envs.looks.looks_key` (its name and the ranges' digest)
    looks: str = field(default="plain", metadata={KEYED_OFF_DEFAULT: True})

    def __post_init__(self):
        if self.terrain_seed is None:
            object.__setattr__(self, "terrain_seed", EVALUATION.seed(self.seed))
        object.__setattr__(self, "controller", controller_for_runs(self.controller))
        if self.steering not in STEERING:
            raise ValueError(f"steering must be one of {STEERING}, got {self.steering!r}")

    @property
    def slug(self) -> str:
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", self.policy.replace("/", "_"))[-80:]
        suffix = profile_suffix(self.profile) + looks_suffix(self.looks)
        return f"{name}-{Path(self.trail).stem}{suffix}-seed{self.seed}"


def trail_runs(
    policies: Sequence[str | Any],
    trail: str,
    repeats: int = 1,
    profile: str = DEFAULT_PROFILE,
    steering: str = "operator",
    controller_config: ControllerConfig | None = None,
    looks: str = "plain",
) -> list[TrailRun]:
    """Every policy (a spec, a policy object or a `PolicyChoice`, `semloco.bench.policy_specs`)
    × ``repeats`` seeds on ``trail`` as run specs, with the digests they are stored by: a run
    walked with other terrain physics, another checkpoint under the same file name, other
    controller settings or other looks is walked again, not reused."""
    choices = policy_choices(policies)
    physics = physics_digest(trail)
    controller = controller_for_runs(controller_config)
    key = looks_key(looks)
    return [
        TrailRun(
            c.name,
            trail,
            seed,
            physics,
            c.digest,
            profile=profile,
            steering=steering,
            controller=controller,
            instance=c.instance,
            looks=key,
        )
        for c in choices
        for seed in range(repeats)
    ]


def run_one(run: TrailRun, max_failures: int = 50, max_episode_s: float | None = None) -> TrailResult:
    """Walk ``run.trail`` with ``run.policy``; the run's result (see the module docstring)."""
    from semloco.envs import make_terrain_env
    from semloco.envs.tasks import TRAIL_END_MARGIN_M
    from semloco.envs.wrappers import RecoverFromFailures

    policy = PolicyChoice(run.policy, run.checkpoint, run.instance).build(run.seed)
    # a policy that reads no image gets none: the frame is most of a step's cost outside the
    # controller, and the physics does not depend on rendering
    base = make_terrain_env(
        trail=run.trail,
        action_mode="skill",
        terrain_seed=run.terrain_seed,
        camera=policy.needs_image,
        image_size=policy.image_size,
        max_episode_s=max_episode_s,
        profile=run.profile,
        controller_config=run.controller,
        looks=looks_of_key(run.looks),
    )
    env = RecoverFromFailures(base, max_failures=max_failures)
    t0 = time.perf_counter()
    try:
        obs, info = env.reset(seed=run.seed)
        policy.reset(env)
        xs, ys, terrains, speeds, energy = [info["x_m"]], [info["y_m"]], [], [], 0.0
        commands = []
        done = False
        while not done:
            action = policy(obs, info)
            if run.steering == "operator":
                action = operator_steers(action, base.robot.privileged_state())
            commands.append(float(action[0]))
            obs, _, terminated, truncated, info = env.step(action)
            xs.append(info["x_m"])
            ys.append(info["y_m"])
            terrains.append(info["terrain"])
            speeds.append(info["speed_mps"])
            energy += info["energy_j"]
            done = terminated or truncated
        end_x = info["x_m"]
        reached = end_x >= base.task.trail.length_m - TRAIL_END_MARGIN_M  # where the env truncates
        failures = info["failure_log"]
        time_s = info["time_s"]
    finally:
        env.close()
    dt = base.timing.skill_dt_s
    per_terrain = {}
    terr = np.array(terrains)
    for name in dict.fromkeys(terrains):
        sel = terr == name
        per_terrain[name] = round(float(np.mean(np.array(speeds)[sel])), 4)
    keep = np.unique(np.linspace(0, len(xs) - 1, min(len(xs), 600)).round().astype(int))
    return TrailResult(
        **spec_fields(run),
        trail_length_m=base.task.trail.length_m,
        completed=bool(reached),
        traversal_time_s=round(float(time_s), 2),
        failures=len(failures),
        failure_log=tuple(Failure.from_json(f) for f in failures),
        mean_speed_mps=round(float((end_x - xs[0]) / max(time_s, dt)), 4),
        mean_command_mps=round(float(np.mean(commands)), 4),
        speed_by_terrain_mps=per_terrain,
        energy_j=round(energy, 1),
        path=TrailPath(x_m=tuple(round(xs[i], 3) for i in keep), y_m=tuple(round(ys[i], 3) for i in keep)),
        wall_s=round(time.perf_counter() - t0, 1),
        privileged=bool(policy.privileged),
    )


def run_trail_bench(
    policies: Sequence[str | Any],
    trail: str = "paper_test_trail",
    repeats: int = 1,
    workers: int = 1,
    out: Path | str | None = None,
    progress=None,
    max_failures: int = 50,
    max_episode_s: float | None = None,
    ray_address: str | None = None,
    profile: str = DEFAULT_PROFILE,
    steering: str = "operator",
    controller_config: ControllerConfig | None = None,
    inline: bool | None = None,
    looks: str = "plain",
) -> TrailReport:
    """Every policy × ``repeats`` seeds on ``trail``; returns the report (runs + summary table).

    ``policies`` are specs (``"fixed-slow"``, ``"learned:CKPT"``, a plug-in
    ``"module:factory?key=value"``) or policy objects (`semloco.policies.protocol`); an
    object is named in tables by its ``describe()["spec"]`` or ``name`` and stored runs are
    keyed by that name and a digest of the pickled object. ``inline`` runs the runs in this
    process one after another (`semloco.bench.runner.run_all`); None: when ``workers`` is 1.

    ``profile`` is the simulated robot (`semloco.robot.profiles`: ``"a1"``, the real one's
    actuators and sensing, or ``"ideal"``); ``steering`` who steers (`STEERING`);
    ``controller_config`` the controller's settings (None: the env's defaults); ``looks`` the
    camera's range of looks (`semloco.envs.looks`: ``"plain"``, ``"train"``, ``"heldout"``).
    All four are part of every stored run's key (`trail_runs`).

    ``ray_address`` (``"auto"``, ``"local"`` or ``"ray://HOST:PORT"``) runs the runs as Ray tasks
    instead of local processes (``pip install 'semloco[ray]'``); each run is the same function
    with the same seed, so the numbers do not depend on where it ran.

    Policies and the trail are checked before any walking. With ``out``, each run's JSON is
    stored in ``out/runs/`` and reused when present (resume).
    """
    from semloco.terrain import load_trail

    if repeats < 1 or workers < 1:
        raise ValueError(f"repeats and workers must be ≥ 1, got {repeats}, {workers}")
    load_trail(trail)  # an unknown trail fails here
    robot_profile(profile)  # an unknown profile too (an unknown steering: building the specs)
    inline = workers == 1 if inline is None else inline
    # an unknown name, a bad checkpoint or an object that cannot travel fails here
    choices = policy_choices(policies, check=True, picklable=not inline or ray_address is not None)
    specs = trail_runs(choices, trail, repeats, profile, steering, controller_config, looks)
    runs = run_specs(
        run_one,
        specs,
        TrailResult,
        args=(max_failures, max_episode_s),
        workers=workers,
        run_dir=Path(out) / "runs" if out is not None else None,
        ray_address=ray_address,
        progress=progress,
        inline=inline,
    )
    report = TrailReport(
        trail=trail,
        profile=profile,
        steering=steering,
        looks=None if looks == "plain" else looks,
        repeats=repeats,
        workers=workers,
        wall_s=round(runs.wall_s, 1),
        summary=summarize(runs.results),
        runs=runs.results,
    )
    if out is not None:
        write_trail_report(report, Path(out))
    return report


def progress_line(res: TrailResult) -> None:
    """One line on stderr for a finished run."""
    print(
        f"  {res.policy} seed {res.seed}: {res.traversal_time_s / 60:.2f} min, "
        f"{res.failures} failure{'' if res.failures == 1 else 's'} ({res.wall_s} s)",
        file=sys.stderr,
        flush=True,
    )
