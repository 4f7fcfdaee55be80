"""An env step of a reference commit against this checkout, camera on, step-interleaved.

Run it from the repository with the project's venv python::

    python benchmarks/env_step_ab.py [--ref 5227cf5] [--ref-tree PATH] [--repeats 3]
                                     [--steps 200] [--chunk 5] [--envs trail,field]
                                     [--out docs/results/perf_round3/env_step.json]

Each of `WORKERS` (the reference; this checkout; this checkout on the reference's stance-QP
solver) walks each env in one long-lived subprocess, ``PYTHONPATH=<tree>/src`` and one BLAS /
OpenMP thread (as `compare.py` runs them): ``make_terrain_env(trail="mixed_short")`` and
``make_field_env(field="road_around_deep_grass")``, 424×240 front camera, at 1 m/s with a slow
weave. Per repeat every worker resets its env with the repeat's seed, then the workers take
turns ``--chunk`` steps at a time, the order rotated each round, so that whatever else loads
the shared machine loads them alike. Each step is timed in CPU seconds of its worker
(``time.process_time``: all its threads, Mesa's rasteriser threads included) and in wall
seconds; the first step of a repeat (every tile uploaded) is left out of the medians.

Per env and repeat the report holds each worker's median step and its ratio to the
reference's; the headline is the median over repeats of the CPU-time ratio. Every step's
image is hashed (SHA-256) in every worker, and the report says which workers drew every frame
of every repeat as the reference did: ``new_proxqp`` walks as 5227cf5 does and must.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import (
    ROOT,
    Tree,
    check_import,
    checkout_sha,
    machine_info,
    ref_worktree,
    resolve_ref,
    tree_env,
    write_report,
)

WORKERS = {"old": ("old", "default"), "new": ("new", "default"), "new_proxqp": ("new", "proxqp")}
"""Who walks: the reference, this checkout as it is (DAQP, its default stance-QP solver), and
this checkout on ProxQP, the reference's solver, with which it walks as the reference did (so
its frames must be the reference's, bit for bit)."""

ENVS = {
    "trail": ("make_terrain_env", {"trail": "mixed_short"}),
    "field": ("make_field_env", {"field": "road_around_deep_grass"}),
    "trail_no_camera": ("make_terrain_env", {"trail": "mixed_short", "camera": False}),
}
DEFAULT_ENVS = ("trail", "field")
"""What runs without ``--envs``; ``trail_no_camera`` shows what the step costs without a frame."""

# A worker: builds the env, then answers one JSON line per command line read from stdin:
# "reset SEED" or "steps N" (N steps: per step CPU s, wall s and the image's SHA-256).
_WORKER = """
import hashlib, json, sys, time
import numpy as np
import semloco.envs as envs
maker, kwargs, solver = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3]
if solver != "default":  # the stance-QP solver named (a tree with a choice of solvers)
    from semloco.control import ControllerConfig, MpcConfig
    dt_s = envs.EnvTiming().control_dt_s
    kwargs["controller_config"] = ControllerConfig(control_dt_s=dt_s, mpc=MpcConfig(solver=solver))
env = getattr(envs, maker)(**kwargs)
k = 0
print(json.dumps({"ready": True}), flush=True)
for line in sys.stdin:
    verb, arg = line.split()
    if verb == "reset":
        env.reset(seed=int(arg))
        k = 0
        print(json.dumps({"reset": int(arg)}), flush=True)
        continue
    cpu, wall, digests = [], [], []
    for _ in range(int(arg)):
        action = np.array([1.0, 0.3 * np.sin(k / 5.0)], np.float32)
        c0, w0 = time.process_time(), time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        digests.append(hashlib.sha256(obs["image"].tobytes()).hexdigest())
        k += 1
        if terminated or truncated:
            env.reset(seed=k)
    print(json.dumps({"cpu_s": cpu, "wall_s": wall, "digests": digests}), flush=True)
env.close()
"""


class Worker:
    """One tree's env in a subprocess, driven line by line."""

    def __init__(self, python: str, tree: Tree, env: str, solver: str = "default") -> None:
        maker, kwargs = ENVS[env]
        self.tree = tree
        self.proc = subprocess.Popen(
            [python, "-c", _WORKER, maker, json.dumps(kwargs), solver],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=tree_env(tree), cwd=tree.root,
        )  # fmt: skip
        self._read()

    def _read(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.tree.label} worker ended (exit {self.proc.wait()})")
        return json.loads(line)

    def ask(self, command: str) -> dict:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def one_repeat(workers: dict, seed: int, steps: int, chunk: int) -> dict:
    """Every worker's env from ``seed``, ``steps`` steps in chunks taken in turn (the order
    rotated each round): the median step times, the ratios to ``old`` and which workers drew
    every frame as ``old`` did."""
    runs = {label: {"cpu_s": [], "wall_s": [], "digests": []} for label in workers}
    for w in workers.values():
        w.ask(f"reset {seed}")
    labels = list(workers)
    for c in range(0, steps, chunk):
        turn = (c // chunk) % len(labels)
        for label in labels[turn:] + labels[:turn]:
            got = workers[label].ask(f"steps {min(chunk, steps - c)}")
            for key in runs[label]:
                runs[label][key] += got[key]
    out: dict = {"seed": seed, "steps": steps}
    out["frames_identical_to_old"] = {k: r["digests"] == runs["old"]["digests"] for k, r in runs.items()}
    for unit in ("cpu_s", "wall_s"):
        med = {label: float(np.median(r[unit][1:])) for label, r in runs.items()}  # first: uploads
        out[f"{unit[:-2]}_ms_median"] = {label: 1e3 * v for label, v in med.items()}
        out[f"{unit[:-2]}_ratio_to_old"] = {
            label: v / med["old"] for label, v in med.items() if label != "old"
        }
    out["frames_sha256"] = {
        k: hashlib.sha256("".join(r["digests"]).encode()).hexdigest() for k, r in runs.items()
    }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default="5227cf5")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--chunk", type=int, default=5)
    parser.add_argument("--envs", default=",".join(DEFAULT_ENVS), help="of " + ", ".join(ENVS))
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--ref-tree", type=Path, help="a checkout of REF (default: build/ref-<sha>, made)")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "env-step-ab.json")
    args = parser.parse_args()
    sha = resolve_ref(ROOT, args.ref)
    old_root = args.ref_tree.resolve() if args.ref_tree else ref_worktree(ROOT, sha, ROOT / "build")
    trees = {"old": Tree("old", old_root, sha), "new": Tree("new", ROOT, "HEAD")}
    for tree in trees.values():
        check_import(args.python, tree)  # each worker must import its own tree's code
    started, machine, envs = time.perf_counter(), machine_info(), {}
    for env in args.envs.split(","):
        workers = {
            label: Worker(args.python, trees[tree], env, solver) for label, (tree, solver) in WORKERS.items()
        }
        try:
            repeats = [one_repeat(workers, seed, args.steps, args.chunk) for seed in range(args.repeats)]
        finally:
            for w in workers.values():
                w.close()
        envs[env] = {"repeats": repeats}
        for unit in ("cpu", "wall"):
            ratios = {
                label: [r[f"{unit}_ratio_to_old"][label] for r in repeats]
                for label in WORKERS
                if label != "old"
            }
            envs[env][f"{unit}_ratio_to_old_median"] = {
                k: float(np.median(v)) for k, v in ratios.items() if v
            }
        envs[env]["frames_identical_to_old"] = {
            label: all(r["frames_identical_to_old"][label] for r in repeats) for label in WORKERS
        }
        print(f"{env}: {json.dumps({k: v for k, v in envs[env].items() if k != 'repeats'})}")
    report = {
        "command": ["python", *sys.argv],
        "ref": args.ref,
        "ref_sha": sha,
        "ref_tree": str(old_root),
        "new_sha": checkout_sha(ROOT),
        "settings": {
            "steps": args.steps,
            "chunk": args.chunk,
            "repeats": args.repeats,
            "envs": ENVS,
            "workers": WORKERS,
        },
        "machine": machine,
        "loadavg_end": machine_info()["loadavg"],
        "envs": envs,
        "wall_s": time.perf_counter() - started,
    }
    write_report(args.out, report)


if __name__ == "__main__":
    main()
