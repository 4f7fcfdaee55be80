"""``semloco bench suite NAME``: a named, versioned protocol of benchmarks, defined as data.

A suite (``envs/suites/NAME.toml``) says which trails, unseen trails, sweep cells and fields
are walked, with how many repeats; the seeds are the first ``repeats`` of the evaluation range
for the walks (`semloco.terrain.seeds.EVALUATION`) and the first ``trials`` of the calibration
range for the sweep, which is a property of the robot and its controller, not of the policies.
`run_suite` runs every part with the existing benchmarks (each resumable in its folder under
``out``) and writes ``suite.json`` and ``suite.md``: per part the figures with their intervals
(`semloco.bench.stats`) and the suite's version.

The version is ``NAME+`` and a digest of everything that changes the suite's numbers: the
suite file, the terrain physics of every trail, field and sweep class (the catalogue's entries
and what the feet stand on), the robot profile, the controller settings, the failure rule and
the seed ranges. `semloco.bench.compare` refuses to compare results of two versions.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from semloco.bench.report import write_report
from semloco.bench.suite_report import SuiteReports, format_suite, suite_figures
from semloco.resources import data_path

if TYPE_CHECKING:
    from semloco.bench.field_results import FieldReport
    from semloco.bench.results import SweepReport, TrailReport, UnseenReport
    from semloco.control import ControllerConfig

PARTS = ("trail", "unseen", "sweep", "field")
"""A suite's parts, in the order they run."""

_PART_KEYS = {
    "trail": {"trails", "repeats"},
    "unseen": {"trails", "repeats"},
    "sweep": {"terrains", "speeds_mps", "trials", "distance_m"},
    "field": {"fields", "repeats"},
}
_OPTIONAL_KEYS = {"distance_m", "max_episode_s", "quick"}
"""Keys a part may leave out: the sweep's long courses, a time limit on each walk (seconds of
simulated time), and the ``[PART.quick]`` table of settings that replace the part's own in the
suite's quick form (``--quick``: a small subset that checks a policy runs, not how well)."""


@dataclass(frozen=True)
class Suite:
    """A suite as its file declares it.

    Attributes
    ----------
    name : the file's stem (``paper-v1``), with ``-quick`` for its quick form.
    description : one line on what it measures.
    parts : part name (`PARTS`) → its settings (the quick form's where ``quick``).
    text_digest : digest of the settings (part of the version).
    """

    name: str
    description: str
    parts: dict[str, dict[str, Any]]
    text_digest: str


def suites_dir() -> Path:
    """Where the shipped suites live (``envs/suites``)."""
    return data_path("envs") / "suites"


def list_suites() -> list[str]:
    """The shipped suites' names."""
    return sorted(p.stem for p in suites_dir().glob("*.toml"))


def load_suite(name_or_path: str | Path, quick: bool = False) -> Suite:
    """A shipped suite by name, or a suite file by path; with ``quick``, its quick form (each
    part's settings replaced by its ``[PART.quick]`` table's; a part without one is left out).

    Raises
    ------
    ValueError
        An unknown suite (the message lists the shipped ones), an unknown part or key, a part
        missing a key, repeats or trials below 1, or ``quick`` for a suite with no quick form.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = suites_dir() / f"{name_or_path}.toml"
    if not path.is_file():
        raise ValueError(f"unknown suite {str(name_or_path)!r}; known: {', '.join(list_suites())}")
    data = tomllib.loads(path.read_text())
    unknown = sorted(set(data) - {"description", *PARTS})
    if unknown:
        raise ValueError(f"{path}: unknown suite keys {unknown}; a suite has description and parts {PARTS}")
    parts = {}
    for part in PARTS:
        if part not in data:
            continue
        settings = _part_settings(path, part, dict(data[part]))
        if quick and "quick" not in settings:
            continue
        if quick:
            settings = _part_settings(path, f"{part}.quick", dict(settings["quick"]), part)
        settings.pop("quick", None)
        parts[part] = settings
    if not parts:
        form = " with a quick form" if quick else ""
        raise ValueError(f"{path}: a suite needs at least one of the parts {PARTS}{form}")
    text = json.dumps(parts, sort_keys=True)
    name = path.stem + ("-quick" if quick else "")
    return Suite(
        name, str(data.get("description", "")), parts, hashlib.sha256(text.encode()).hexdigest()[:16]
    )


def _part_settings(
    path: Path, where: str, settings: dict[str, Any], part: str | None = None
) -> dict[str, Any]:
    part = part or where
    known = _PART_KEYS[part] | _OPTIONAL_KEYS
    extra, missing = sorted(set(settings) - known), sorted(_PART_KEYS[part] - _OPTIONAL_KEYS - set(settings))
    if extra or missing:
        raise ValueError(f"{path}: [{where}] unknown keys {extra}, missing keys {missing}")
    for key in ("repeats", "trials"):
        if key in settings and not (isinstance(settings[key], int) and settings[key] >= 1):
            raise ValueError(f"{path}: [{where}] {key} must be a whole number ≥ 1, got {settings[key]!r}")
    return settings


def suite_version(
    suite: Suite, profile: str, controller_config: ControllerConfig | None = None, looks: str = "plain"
) -> str:
    """``NAME+digest`` of everything that changes the suite's numbers (the module docstring);
    ``looks``, the camera's range of looks, enters it by its `semloco.envs.looks.looks_key`
    (the plain look adds nothing, so versions from before the ranges stand)."""
    from semloco.bench.field import field_digest
    from semloco.bench.runner import controller_for_runs, physics_digest
    from semloco.config import settings_digest
    from semloco.envs.config import EnvConfig
    from semloco.terrain import load_catalogue
    from semloco.terrain.catalogue import catalogue_digest
    from semloco.terrain.seeds import CALIBRATION, EVALUATION

    catalogue = load_catalogue()
    parts = suite.parts
    trails = [*parts.get("trail", {}).get("trails", ()), *parts.get("unseen", {}).get("trails", ())]
    physics = {
        "trails": {t: physics_digest(t) for t in trails},
        "fields": {f: field_digest(f) for f in parts.get("field", {}).get("fields", ())},
        "sweep": catalogue_digest([catalogue[t] for t in parts.get("sweep", {}).get("terrains", ())]),
    }
    everything = {
        "suite": suite.text_digest,
        "physics": physics,
        "profile": profile,
        "controller": settings_digest(controller_for_runs(controller_config)),
        "failure_rule": EnvConfig().failure_rule(),
        "seeds": [EVALUATION.seed(0), CALIBRATION.seed(0)],
    }
    if looks != "plain":
        from semloco.envs.looks import looks_key

        everything["looks"] = looks_key(looks)
    text = json.dumps(everything, sort_keys=True, default=str)
    return f"{suite.name}+{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def run_suite(
    name_or_path: str | Path,
    policies: Sequence[str | Any],
    out: Path | str,
    workers: int = 1,
    ray_address: str | None = None,
    profile: str | None = None,
    controller_config: ControllerConfig | None = None,
    progress: Callable[[Any], None] | None = None,
    inline: bool | None = None,
    parts: Sequence[str] | None = None,
    quick: bool = False,
    looks: str = "plain",
) -> dict[str, Any]:
    """Run every part of a suite for ``policies`` (specs or policy objects); write
    ``out/suite.json`` and ``out/suite.md``; return the suite's JSON.

    Each part's runs are stored under ``out/<part>/`` and reused by a later call (resume).
    ``profile`` (None: the default robot) and ``controller_config`` as in every benchmark;
    ``inline`` as in `semloco.bench.trail.run_trail_bench`. ``parts`` runs only those of the
    suite's parts (None: all); the JSON's ``"parts_missing"`` names the others, so a partial
    result says it is one (a later call with every part completes it from the stored runs).
    ``quick`` runs the suite's quick form (`load_suite`), a version of its own. ``looks`` is
    the camera's range of looks for the parts that walk a policy (the sweep walks without a
    camera); a range other than plain is a version of its own.
    """
    from semloco.bench.policy_specs import policy_choices
    from semloco.envs.looks import check_looks
    from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile

    suite = load_suite(name_or_path, quick)
    wanted = list(suite.parts) if parts is None else list(parts)
    unknown = sorted(set(wanted) - set(suite.parts))
    if unknown:
        raise ValueError(f"suite {suite.name!r} has no parts {unknown}; its parts: {list(suite.parts)}")
    chosen = Suite(suite.name, suite.description, {p: s for p, s in suite.parts.items() if p in wanted}, "")
    profile = profile or DEFAULT_PROFILE
    robot_profile(profile)
    check_looks(looks)
    names = [c.name for c in policy_choices(policies, check=True)]  # bad policies fail here
    out = Path(out)
    kw = {
        "workers": workers,
        "ray_address": ray_address,
        "profile": profile,
        "controller_config": controller_config,
    }
    walked = {**kw, "looks": looks}  # the parts that walk a policy see the looks
    reports = SuiteReports(
        trail=_trail_part(chosen, policies, out, progress, inline, walked),
        unseen=_unseen_part(chosen, policies, out, progress, inline, walked),
        sweep=_sweep_part(chosen, out, inline, kw),
        field=_field_part(chosen, policies, out, inline, walked),
    )
    data = {
        "suite": suite.name,
        "version": suite_version(suite, profile, controller_config, looks),
        "description": suite.description,
        "profile": profile,
        **({} if looks == "plain" else {"looks": looks}),
        "policies": names,
        "parts_missing": [p for p in suite.parts if p not in wanted],
        "figures": suite_figures(reports),
    }
    settings = {"suite": suite.name, "version": data["version"], "profile": profile}
    write_report(out, "suite", data, markdown=format_suite(data), settings=settings)
    return data


def _trail_part(suite, policies, out, progress, inline, kw) -> dict[str, TrailReport] | None:
    from semloco.bench.trail import run_trail_bench

    part = suite.parts.get("trail")
    if part is None:
        return None
    return {
        t: run_trail_bench(
            policies,
            t,
            part["repeats"],
            out=out / "trail" / Path(t).stem,
            progress=progress,
            inline=inline,
            max_episode_s=part.get("max_episode_s"),
            **kw,
        )
        for t in part["trails"]
    }


def _unseen_part(suite, policies, out, progress, inline, kw) -> UnseenReport | None:
    from semloco.bench.unseen import run_unseen_bench

    part = suite.parts.get("unseen")
    if part is None:
        return None
    return run_unseen_bench(
        policies, part["trails"], part["repeats"], out=out / "unseen", progress=progress, inline=inline,
        max_episode_s=part.get("max_episode_s"), **kw,
    )  # fmt: skip


def _sweep_part(suite, out, inline, kw) -> SweepReport | None:
    from semloco.bench.sweep import run_sweep
    from semloco.bench.sweep_report import write_sweep_report

    part = suite.parts.get("sweep")
    if part is None:
        return None
    report = run_sweep(
        list(part["terrains"]), tuple(part["speeds_mps"]), part["trials"], kw["workers"],
        run_dir=out / "sweep" / "runs", ray_address=kw["ray_address"], profile=kw["profile"],
        controller_config=kw["controller_config"], distance_m=part.get("distance_m"), inline=inline,
    )  # fmt: skip
    write_sweep_report(report, out / "sweep")
    return report


def _field_part(suite, policies, out, inline, kw) -> FieldReport | None:
    from semloco.bench.field import run_field_bench

    part = suite.parts.get("field")
    if part is None:
        return None
    return run_field_bench(
        policies, part["fields"], part["repeats"], out=out / "field", inline=inline,
        max_episode_s=part.get("max_episode_s"), **kw,
    )  # fmt: skip
