"""Side-by-side performance of two semloco trees: a reference commit (old) and this checkout (new).

Run it from the repository with the project's venv python (or ``make bench-compare REF=<commit>``)::

    python benchmarks/compare.py [--ref 72f00a6] [--repeats 3] [--only tick,env,env_nocam,trail,field]
                                 [--quick] [--out build/bench-compare.json] [--python PATH]
                                 [--env-trail paper_test_trail]

``REF`` is checked out once into a git worktree ``build/ref-<sha>`` (reused by later calls).
Every measurement is a fresh subprocess of the same python, ``PYTHONPATH=<tree>/src``, and the
two trees take turns (old, new, old, new, ...) so that whatever else loads the machine loads
both alike. The figures (new/old ratios: below 1 is faster, except the real-time factor):

=============================  ==========  ======================================================
figure                         group       source
=============================  ==========  ======================================================
tick_ms_median, tick_ms_p99,   tick        ``semloco walk --speed 1.0 --duration 10 --json``
realtime_factor
env_step_ms_median,            env         ``semloco bench env --json`` (paper_test_trail, camera)
env_reset_s_median
env_step_ms_median_no_camera   env_nocam   `NO_CAMERA_SNIPPET`, the same code in both trees
trail_wall_s                   trail       ``semloco bench trail --trail mixed_short
                                           --policies fixed-slow --workers 1 --json``, a fresh
                                           folder each time (nothing resumed)
field_step_ms_median           field       `FIELD_SNIPPET`: ``make_field_env`` on
                                           road_around_deep_grass, camera on (not run by
                                           default: the reference must have fields)
=============================  ==========  ======================================================
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_REF = "72f00a6"
GROUPS = ("tick", "env", "env_nocam", "trail", "field")
DEFAULT_GROUPS = ("tick", "env", "env_nocam", "trail")
"""What runs without ``--only``: ``field`` needs a reference that has fields (issue 17 on)."""

# Times steps exactly as semloco.bench.env_perf.run_env_perf does: the trail env with
# camera=False (which REF's `semloco bench env` cannot ask for) and the field env (which it
# does not know); both trees run this same code.
_STEP_TIMING = """
import json, sys, time
import numpy as np
import semloco.envs as envs
name, steps = sys.argv[1], int(sys.argv[2])
# the env's entry point; a tree older than the composed env has only its class
make = getattr(envs, "ENV_MAKER", None) or getattr(envs, "ENV_CLASS")
env = make(ENV_ARGS)
try:
    env.reset(seed=0)
    action = np.array([1.0, 0.0], np.float32)
    step_s = []
    for _ in range(steps):
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        step_s.append(time.perf_counter() - t0)
        if terminated or truncated:
            env.reset()
finally:
    env.close()
print(json.dumps({"step_ms_median": 1e3 * float(np.median(step_s)), "steps": steps}))
"""


def _step_timing(entry: tuple[str, str], env_args: str) -> str:
    """A script timing ``steps`` env steps at 1 m/s: ``python -c SCRIPT NAME STEPS``; ``entry``
    is the env's entry point and, for older trees, its class."""
    maker, env_class = entry
    return (
        _STEP_TIMING.replace("ENV_MAKER", maker).replace("ENV_CLASS", env_class).replace("ENV_ARGS", env_args)
    )


NO_CAMERA_SNIPPET = _step_timing(("make_terrain_env", "A1TerrainEnv"), "trail=name, camera=False")
FIELD_SNIPPET = _step_timing(("make_field_env", "A1FieldEnv"), "field=name")


@dataclass(frozen=True)
class Figure:
    """One compared number: its name in the report, the group that measures it, its key there."""

    name: str
    group: str
    key: str
    unit: str
    better: str  # "lower" or "higher"


FIGURES = (
    Figure("tick_ms_median", "tick", "tick_ms_median", "ms", "lower"),
    Figure("tick_ms_p99", "tick", "tick_ms_p99", "ms", "lower"),
    Figure("realtime_factor", "tick", "realtime_factor", "x", "higher"),
    Figure("env_step_ms_median", "env", "step_ms_median", "ms", "lower"),
    Figure("env_reset_s_median", "env", "reset_s_median", "s", "lower"),
    Figure("env_step_ms_median_no_camera", "env_nocam", "step_ms_median", "ms", "lower"),
    Figure("trail_wall_s", "trail", "wall_s", "s", "lower"),
    Figure("field_step_ms_median", "field", "step_ms_median", "ms", "lower"),
)


@dataclass(frozen=True)
class Settings:
    """What each group runs: the walk, the env steps and the trail-bench runs."""

    walk_duration_s: float = 10.0
    env_trail: str = "paper_test_trail"
    env_field: str = "road_around_deep_grass"
    env_steps: int = 30
    trail: str = "mixed_short"
    trail_policies: str = "fixed-slow"

    def __post_init__(self) -> None:
        if not self.walk_duration_s > 0.0:
            raise ValueError(f"walk_duration_s must be > 0, got {self.walk_duration_s}")
        if self.env_steps < 1:
            raise ValueError(f"env_steps must be ≥ 1, got {self.env_steps}")


QUICK = Settings(walk_duration_s=3.0, env_steps=5)


@dataclass(frozen=True)
class Tree:
    """A source tree to measure: ``label`` is "old" or "new"; its code is ``root/src``."""

    label: str
    root: Path
    sha: str


def git(repo: Path, *args: str) -> str:
    """Run ``git -C repo args...`` and return its stripped stdout (raises on failure)."""
    done = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"git {' '.join(args)} failed in {repo}: {done.stderr.strip()}")
    return done.stdout.strip()


def resolve_ref(repo: Path, ref: str) -> str:
    """The full sha of the commit ``ref`` names in ``repo``; ValueError naming ``ref`` if none."""
    done = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--verify", "--quiet", f"{ref}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0 or not done.stdout.strip():
        raise ValueError(f"REF {ref!r} is not a commit in {repo}")
    return done.stdout.strip()


def checkout_sha(repo: Path) -> str:
    """``git rev-parse HEAD`` of ``repo``, with "+dirty" when tracked or untracked files differ."""
    sha = git(repo, "rev-parse", "HEAD")
    return sha + "+dirty" if git(repo, "status", "--porcelain") else sha


def ref_worktree(repo: Path, sha: str, build_dir: Path) -> Path:
    """A clean detached worktree of ``sha`` at ``build_dir/ref-<sha[:12]>``, made if missing."""
    path = build_dir / f"ref-{sha[:12]}"
    if path.exists():
        head = git(path, "rev-parse", "HEAD")
        if head != sha or git(path, "status", "--porcelain", "--untracked-files=no"):
            raise ValueError(f"{path} exists but is not a clean checkout of {sha} (HEAD {head}); remove it")
        return path
    build_dir.mkdir(parents=True, exist_ok=True)
    git(repo, "worktree", "add", "--detach", str(path), sha)
    return path


def group_argv(group: str, settings: Settings, scratch: Path) -> list[str]:
    """The python arguments that measure ``group``; ``scratch`` is a fresh, empty folder."""
    cli = ["-m", "semloco.cli"]
    if group == "tick":
        return [*cli, "walk", "--speed", "1.0", "--duration", str(settings.walk_duration_s), "--json"]
    if group == "env":
        return [
            *cli,
            "bench",
            "env",
            "--trail",
            settings.env_trail,
            "--steps",
            str(settings.env_steps),
            "--json",
        ]
    if group == "env_nocam":
        return ["-c", NO_CAMERA_SNIPPET, settings.env_trail, str(settings.env_steps)]
    if group == "field":
        return ["-c", FIELD_SNIPPET, settings.env_field, str(settings.env_steps)]
    if group == "trail":
        return [
            *(*cli, "bench", "trail", "--trail", settings.trail, "--policies", settings.trail_policies),
            *("--workers", "1", "--out", str(scratch / "trail"), "--json"),
        ]
    raise ValueError(f"unknown group {group!r}; choose from {', '.join(GROUPS)}")


def tree_env(tree: Tree) -> dict[str, str]:
    """The environment of a subprocess that imports semloco from ``tree`` (and nothing else).

    BLAS/OpenMP run on one thread and the hash seed is fixed, as in the benchmark workers
    (`semloco.bench.procs`): a spare BLAS thread would only add noise on a loaded machine.
    """
    fixed = {
        "PYTHONHASHSEED": "0",
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    # absolute: the subprocess runs in the tree's root, where a relative path would name nothing
    return {**os.environ, **fixed, "PYTHONPATH": str((tree.root / "src").resolve())}


def check_import(python: str, tree: Tree) -> None:
    """Fail unless ``python`` with `tree_env` imports semloco from ``tree.root/src``."""
    done = subprocess.run(
        [python, "-c", "import semloco; print(semloco.__file__)"],
        capture_output=True,
        text=True,
        env=tree_env(tree),
        cwd=tree.root,
    )
    where = Path(done.stdout.strip() or ".").resolve()
    if done.returncode != 0 or (tree.root / "src").resolve() not in where.parents:
        raise RuntimeError(f"{tree.label} tree: semloco imports from {where}, not {tree.root}/src")


def run_group(python: str, tree: Tree, group: str, settings: Settings) -> dict:
    """Measure ``group`` once in a fresh subprocess of ``tree``; one raw repetition."""
    with tempfile.TemporaryDirectory(prefix=f"bench-compare-{group}-") as scratch:
        argv = [python, *group_argv(group, settings, Path(scratch))]
        t0 = time.perf_counter()
        done = subprocess.run(argv, capture_output=True, text=True, env=tree_env(tree), cwd=tree.root)
        process_wall_s = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(
            f"{tree.label} tree, {group}: exit {done.returncode}\n{done.stderr.strip()[-2000:]}"
        )
    lines = [line for line in done.stdout.splitlines() if line.strip()]
    out = json.loads(lines[-1])
    values = {f.name: float(out[f.key]) for f in FIGURES if f.group == group}
    raw = {"group": group, "tree": tree.label, "process_wall_s": process_wall_s, "values": values}
    if group == "trail":
        raw["summary"] = out.get("summary")  # failures and times: the two trees should agree
    return raw


def run_cli_json(python: str, tree: Tree, cli_args: list[str], scratch_prefix: str) -> tuple[dict, float]:
    """Run ``python -m semloco.cli CLI_ARGS --out SCRATCH/out --json`` in ``tree`` (a fresh
    scratch folder, so nothing resumes); its last stdout line as JSON, and the wall time."""
    with tempfile.TemporaryDirectory(prefix=scratch_prefix) as scratch:
        argv = [python, "-m", "semloco.cli", *cli_args, "--out", str(Path(scratch) / "out"), "--json"]
        t0 = time.perf_counter()
        done = subprocess.run(argv, capture_output=True, text=True, env=tree_env(tree), cwd=tree.root)
        wall_s = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{tree.label} tree: exit {done.returncode}\n{done.stderr.strip()[-2000:]}")
    return json.loads([line for line in done.stdout.splitlines() if line.strip()][-1]), wall_s


def write_report(path: Path, report: dict) -> None:
    """Write ``report`` as indented JSON at ``path`` (folders made) and say where."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2, ensure_ascii=False) + "\n")
    print(f"wrote {path}")


def measure(
    python: str,
    trees: tuple[Tree, Tree],
    groups: list[str],
    settings: Settings,
    repeats: int,
    progress: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Every group ``repeats`` times, the two trees in turn: old, new, old, new, ..."""
    raw = []
    for repeat in range(repeats):
        for group in groups:
            for tree in trees:
                row = {"repeat": repeat, **run_group(python, tree, group, settings)}
                raw.append(row)
                if progress is not None:
                    progress(row)
    return raw


def summarize(raw: list[dict], figures: tuple[Figure, ...] = FIGURES) -> dict:
    """Per figure present in ``raw``: old and new values, their medians and the ratio new/old.

    ``raw`` holds repetitions as `run_group` returns them (``tree`` "old"/"new", ``values``
    by figure name). The ratio is None where the old median is 0 or a tree has no value.
    """
    out = {}
    for f in figures:
        values = {
            label: [r["values"][f.name] for r in raw if r["tree"] == label and f.name in r["values"]]
            for label in ("old", "new")
        }
        if not values["old"] and not values["new"]:
            continue
        medians = {label: float(np.median(v)) if v else None for label, v in values.items()}
        old, new = medians["old"], medians["new"]
        out[f.name] = {
            "unit": f.unit,
            "better": f.better,
            "old": values["old"],
            "new": values["new"],
            "old_median": old,
            "new_median": new,
            "ratio": new / old if old and new is not None else None,
        }
    return out


def format_table(summary: dict) -> str:
    """The summary as a Markdown table: figure, unit, old and new medians, new/old."""

    def cell(x):
        return "-" if x is None else f"{x:.4g}"

    lines = [
        "| figure | unit | old median | new median | new/old | better |",
        "|---|---|---|---|---|---|",
    ]
    for name, s in summary.items():
        row = [name, s["unit"], cell(s["old_median"]), cell(s["new_median"]), cell(s["ratio"]), s["better"]]
        lines.append("| " + " | ".join(map(str, row)) + " |")
    return "\n".join(lines)


def machine_info() -> dict:
    """Where the figures were taken: enough to tell two machines apart."""
    return {
        "node": platform.node(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def parse_groups(text: str) -> list[str]:
    """``--only``'s comma-separated groups, checked against `GROUPS`, in the order given."""
    groups = [g.strip() for g in text.split(",") if g.strip()]
    bad = [g for g in groups if g not in GROUPS]
    if bad or not groups:
        raise ValueError(f"--only {text!r}: unknown group(s) {bad}; choose from {', '.join(GROUPS)}")
    return list(dict.fromkeys(groups))


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be ≥ 1, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``benchmarks/compare.py``."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ref", default=DEFAULT_REF, help="the old commit (default: %(default)s)")
    p.add_argument(
        "--repeats", type=_positive_int, default=None, help="alternating repetitions per tree (3; --quick: 1)"
    )
    p.add_argument(
        "--only", default=",".join(DEFAULT_GROUPS), help="comma-separated groups: " + ", ".join(GROUPS)
    )
    p.add_argument("--quick", action="store_true", help="a smoke run: 1 repeat, 3 s walk, 5 env steps")
    p.add_argument("--out", type=Path, default=ROOT / "build" / "bench-compare.json", help="JSON report")
    p.add_argument("--python", default=sys.executable, help="the python both trees run with")
    p.add_argument(
        "--env-trail",
        default=Settings.env_trail,
        help="trail of the env and env_nocam groups (default: %(default)s; e.g. course_deep_grass "
        "to time a stretch of vegetation)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Measure, print the table and write the JSON report; 0 on success."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        groups = parse_groups(args.only)
        ref_sha = resolve_ref(ROOT, args.ref)
        old = Tree("old", ref_worktree(ROOT, ref_sha, ROOT / "build"), ref_sha)
    except ValueError as e:
        parser.error(str(e))
    new = Tree("new", ROOT, checkout_sha(ROOT))
    settings = dataclasses.replace(QUICK if args.quick else Settings(), env_trail=args.env_trail)
    repeats = args.repeats or (1 if args.quick else 3)
    for tree in (old, new):
        check_import(args.python, tree)

    def progress(row):
        figures = ", ".join(f"{k} {v:.4g}" for k, v in row["values"].items())
        print(f"  [{row['repeat'] + 1}/{repeats}] {row['group']} {row['tree']}: {figures}", file=sys.stderr)

    started, machine = time.perf_counter(), machine_info()
    raw = measure(args.python, (old, new), groups, settings, repeats, progress)
    summary = summarize(raw)
    report = {
        "command": [sys.executable, *sys.argv] if argv is None else ["compare.py", *argv],
        "ref": args.ref,
        "ref_sha": ref_sha,
        "ref_tree": str(old.root),
        "new_sha": new.sha,
        "new_tree": str(new.root),
        "python": args.python,
        "machine": machine,
        "loadavg_end": machine_info()["loadavg"],
        "settings": asdict(settings),
        "repeats": repeats,
        "groups": groups,
        "raw": raw,
        "figures": summary,
        "ratios": {name: s["ratio"] for name, s in summary.items()},
        "wall_s": time.perf_counter() - started,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))
    print(f"old {ref_sha[:12]} ({args.ref}) vs new {new.sha[:12]}{new.sha[40:]}, {repeats} repeat(s)")
    print(format_table(summary))
    print(f"report: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
