"""Cost of each stage of the control tick, in a reference commit (old) and this checkout (new).

Run it from the repository with the project's venv python::

    python benchmarks/stage_costs.py [--ref 96b0be5 | --ref-tree PATH] [--repeats 3] \
        [--out build/stage-costs.json]

It answers "does each compiled kernel pay on its own?": every stage of a tick (sensing and
kinematics, the trot scheduler, the estimator, the foot targets, the MPC's condensed cost,
the QP, the joint command, the simulated robot's motor law and sensors) is timed in both
trees by the same wrapper, on the same 10 s walk at 1 m/s, in fresh subprocesses that take
turns (old, new, old, ...), as in `compare.py`, whose worktree helpers it uses. The figures
are microseconds per control tick (the wrapper's own ~0.3 µs per call included, alike in
both trees) and new/old ratios: the mean over the walk's calls, and the median call times
the calls per tick (on a shared machine the mean carries other processes' time slices).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, Tree, checkout_sha, machine_info, ref_worktree, resolve_ref, tree_env, write_report

DEFAULT_REF = "96b0be5"  # the last commit before the compiled kernels

# the default stance-QP solver: DAQP, and ProxQP up to 5227cf5 (found in that order)
_QP_MODULES, _QP_CLASSES = "semloco.control.qp_solvers|semloco.control.qp_backend", "DaqpQp|DenseProxQp"

# (label, module, class, method): present under these names in both trees ("a|b": the class
# is in module a in one tree, b in the other; a class "A|B": class A in one tree, B in the
# other; class "": a function of the module)
STAGES = (
    ("tick (controller step)", "semloco.control.controller", "LocomotionController", "step"),
    ("sense: attitude, leg kinematics", "semloco.control.controller", "LocomotionController", "_sense"),
    ("schedule: trot scheduler", "semloco.control.controller", "LocomotionController", "_schedule"),
    (
        "estimate: ground and velocity",
        "semloco.control.state_estimator|semloco.control.estimation",
        "StateEstimator",
        "update",
    ),
    ("foot events", "semloco.control.foot_targets", "FootPlanner", "track_events"),
    ("foot targets: swing, stance", "semloco.control.foot_targets", "FootPlanner", "plan"),
    ("stance plan: horizon contacts", "semloco.control.controller", "LocomotionController", "_stance_plan"),
    ("stance QP stage (all below)", "semloco.control.stance_qp", "StanceQp", "solve"),
    ("MPC condensed cost", "semloco.control.mpc", "ConvexMpc", "_condensed_cost"),
    # from 4acdc72 the tick's problem, cost and warm start are one compiled call
    ("problem, cost, warm start (one call)", "semloco.control.stance_qp", "", "_fill_problem_and_qp"),
    ("QP solve (DAQP, ProxQP)", _QP_MODULES, _QP_CLASSES, "solve"),
    ("command: IK, J⁻¹, Jᵀf", "semloco.control.controller", "LocomotionController", "_compose"),
    ("robot: clamp, motor law, physics", "semloco.robot.mujoco_robot", "MujocoRobot", "apply"),
    ("robot: sensors", "semloco.robot.mujoco_robot", "MujocoRobot", "read_state"),
)

SNIPPET = """
import importlib, json, sys, time
stages = json.loads(sys.argv[1])
spent = [0.0] * len(stages)
calls = [[] for _ in stages]  # each call's time: medians resist other processes' time slices
def timed(k, f):
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            dt = time.perf_counter() - t0
            spent[k] += dt
            calls[k].append(dt)
    return wrapper
def owner_of(modules, classes, method):
    for module in modules.split("|"):  # where the class is in one tree or the other
        try:
            found = importlib.import_module(module)
        except ImportError:
            continue
        for cls in classes.split("|"):
            owner = getattr(found, cls, None) if cls else found
            if owner is not None and hasattr(owner, method):
                return owner
    return None  # absent from this tree: its row stays 0
for k, (_, modules, classes, method) in enumerate(stages):
    owner = owner_of(modules, classes, method)
    if owner is not None:
        setattr(owner, method, timed(k, getattr(owner, method)))
from semloco.control.controller import LocomotionController
from semloco.sim.walk import WalkConfig, run_walk
ticks = [0]
step = LocomotionController.step
def counted(self, *args, **kwargs):
    ticks[0] += 1
    return step(self, *args, **kwargs)
LocomotionController.step = counted
run_walk(WalkConfig(speed_mps=1.0, duration_s=2.0, seed=0))  # compile and warm up
spent[:] = [0.0] * len(stages)
for c in calls:
    c.clear()
ticks[0] = 0
run_walk(WalkConfig(speed_mps=1.0, duration_s=10.0, seed=0))
def median_per_tick(c):
    return 1e6 * sorted(c)[len(c) // 2] * len(c) / ticks[0] if c else 0.0
print(json.dumps({
    "ticks": ticks[0],
    "us_per_tick": [1e6 * s / ticks[0] for s in spent],
    "median_us_per_tick": [median_per_tick(c) for c in calls],
}))
"""


def run_tree(python: str, tree: Tree) -> dict:
    out = subprocess.run(
        [python, "-c", SNIPPET, json.dumps(STAGES)],
        env=tree_env(tree),
        cwd=tree.root,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default=DEFAULT_REF, help="the old commit (default: %(default)s)")
    parser.add_argument(
        "--ref-tree",
        type=Path,
        help="an existing clean checkout of the old commit to time instead of a worktree of --ref",
    )
    parser.add_argument("--repeats", type=int, default=3, help="runs per tree (median taken)")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "stage-costs.json")
    parser.add_argument("--python", default=sys.executable)
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be ≥ 1")
    if args.ref_tree is not None:
        sha = checkout_sha(args.ref_tree)
        if sha.endswith("+dirty"):
            parser.error(f"--ref-tree {args.ref_tree} has local changes")
        old = Tree("old", args.ref_tree.resolve(), sha)
    else:
        sha = resolve_ref(ROOT, args.ref)
        old = Tree("old", ref_worktree(ROOT, sha, ROOT / "build"), sha)
    new = Tree("new", ROOT, checkout_sha(ROOT))
    started = time.perf_counter()
    raw: dict[str, list[list[float]]] = {"old": [], "new": []}
    raw_median: dict[str, list[list[float]]] = {"old": [], "new": []}
    for _ in range(args.repeats):
        for tree in (old, new):
            out = run_tree(args.python, tree)
            raw[tree.label].append(out["us_per_tick"])
            raw_median[tree.label].append(out["median_us_per_tick"])
    rows = []
    for k, (label, *_) in enumerate(STAGES):
        row = {"stage": label}
        for key, runs in (("", raw), ("median_", raw_median)):
            old_us = float(np.median([r[k] for r in runs["old"]]))
            new_us = float(np.median([r[k] for r in runs["new"]]))
            # a stage absent from one tree: no ratio
            ratio = new_us / old_us if old_us and new_us else None
            row |= {f"{key}old_us": old_us, f"{key}new_us": new_us, f"{key}ratio": ratio}
        rows.append(row)
    report = {
        "command": [Path(args.python).name, "benchmarks/stage_costs.py", *(argv or sys.argv[1:])],
        "ref": args.ref if args.ref_tree is None else str(args.ref_tree),
        "ref_sha": sha,
        "new_sha": new.sha,
        "machine": machine_info(),
        "repeats": args.repeats,
        "unit": (
            "µs per control tick (median of the repeats): old_us, new_us the mean over the walk's "
            "calls; median_old_us, median_new_us the median call times the calls per tick (what "
            "other processes' time slices on a shared machine leave out)"
        ),
        "stages": rows,
        "raw": raw,
        "raw_median": raw_median,
        "wall_s": time.perf_counter() - started,
    }
    write_report(args.out, report)
    width = max(len(r["stage"]) for r in rows)
    print(f"{'stage':{width}}  old µs  new µs  new/old  (medians: old µs  new µs  new/old)")
    for r in rows:
        cells = []
        for key in ("", "median_"):
            ratio = "" if r[f"{key}ratio"] is None else f"{r[f'{key}ratio']:7.2f}"
            cells.append(f"{r[f'{key}old_us']:6.1f}  {r[f'{key}new_us']:6.1f}  {ratio:>7}")
        print(f"{r['stage']:{width}}  {cells[0]}  {cells[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
