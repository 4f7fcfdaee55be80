"""Env steps per second of gymnasium's async vector env at 1, 2 and 4 envs, default context.

Run it from the repository with the project's venv python::

    python benchmarks/vector_throughput.py [--envs 1 2 4] [--steps 40] [--warmup 3] [--repeats 2] \
        [--trail paper_test_trail] [--out docs/results/perf_round3/vector_throughput.json]

Each measurement is a fresh Python process (nothing rendered in it before the vector env is
made) that builds ``gym.make_vec("semloco/A1Terrain-v0", num_envs=N,
vectorization_mode="async", trail=T)`` with gymnasium's default multiprocessing context (fork
on Linux) and the env's defaults otherwise (the 424 × 240 front camera, ``action_mode
"speed"``), resets it, steps it ``--warmup`` times untimed and then ``--steps`` times timed,
every env asked 1 m/s straight ahead. Env steps per second is ``N × steps / wall time``
(one env step is one skill period, 0.3325 s of simulated time). The envs counts take turns,
``--repeats`` rounds, and the report keeps every round and the median.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, checkout_sha, machine_info

DEFAULT_OUT = ROOT / "docs" / "results" / "perf_round3" / "vector_throughput.json"

CHILD = """
import json, sys, time
import numpy as np, gymnasium as gym, semloco
n, steps, warmup, trail = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
t0 = time.perf_counter()
vec = gym.make_vec("semloco/A1Terrain-v0", num_envs=n, vectorization_mode="async", trail=trail)
try:
    vec.reset(seed=list(range(n)))
    made_s = time.perf_counter() - t0
    action = np.tile(np.array([1.0, 0.0], np.float32), (n, 1))
    for _ in range(warmup):
        vec.step(action)
    t = time.perf_counter()
    for _ in range(steps):
        obs, *_ = vec.step(action)
    wall = time.perf_counter() - t
    lit = bool(obs["image"].any())
    print("RESULT " + json.dumps({"make_and_reset_s": made_s, "wall_s": wall, "frame_lit": lit}))
finally:
    vec.close()
"""


def measure(python: str, n: int, steps: int, warmup: int, trail: str, timeout_s: float) -> dict:
    """One fresh process: N async envs stepped ``steps`` times; its timings."""
    done = subprocess.run(
        [python, "-c", CHILD, str(n), str(steps), str(warmup), trail],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        cwd=ROOT,
    )
    lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"{n} async envs failed (exit {done.returncode}): {done.stderr[-3000:]}")
    r = json.loads(lines[-1].removeprefix("RESULT "))
    r["env_steps_per_s"] = n * steps / r["wall_s"]
    return r


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, nargs="+", default=[1, 2, 4])
    p.add_argument("--steps", type=int, default=40, help="timed steps of the vector env")
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--repeats", type=int, default=2, help="rounds; the envs counts take turns")
    p.add_argument("--trail", default="paper_test_trail")
    p.add_argument("--timeout", type=float, default=600.0, help="seconds for one measurement")
    p.add_argument("--note", default="", help="e.g. what else loaded the machine")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--python", default=sys.executable)
    args = p.parse_args(argv)
    if min(args.envs) < 1 or args.steps < 1 or args.repeats < 1 or args.warmup < 0:
        p.error("--envs, --steps and --repeats must be ≥ 1, --warmup ≥ 0")
    given = sys.argv[1:] if argv is None else argv
    machine_before = machine_info()
    rounds: dict[int, list[dict]] = {n: [] for n in args.envs}
    for k in range(args.repeats):
        for n in args.envs:
            r = measure(args.python, n, args.steps, args.warmup, args.trail, args.timeout)
            rounds[n].append(r)
            print(f"round {k + 1}: {n} async env(s): {r['env_steps_per_s']:.1f} env steps/s", file=sys.stderr)
    one = statistics.median(r["env_steps_per_s"] for r in rounds[min(args.envs)]) / min(args.envs)
    table = {}
    for n, runs in rounds.items():
        rate = statistics.median(r["env_steps_per_s"] for r in runs)
        table[str(n)] = {
            "env_steps_per_s": round(rate, 2),
            "vector_steps_per_s": round(rate / n, 2),
            "speedup_over_one_env": round(rate / one, 2),
            "rounds_env_steps_per_s": [round(r["env_steps_per_s"], 2) for r in runs],
            "make_and_reset_s": [round(r["make_and_reset_s"], 1) for r in runs],
            "frames_rendered": all(r["frame_lit"] for r in runs),
        }
    report = {
        "what": "env steps per second of gym.make_vec('semloco/A1Terrain-v0', num_envs=N, "
        "vectorization_mode='async') with gymnasium's default context (issue 31, deliverable 5)",
        "command": " ".join(["python benchmarks/vector_throughput.py", *given]),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": checkout_sha(ROOT),
        "context": multiprocessing.get_start_method(),
        "env": {"trail": args.trail, "image_size": [424, 240], "action_mode": "speed", "action": [1.0, 0.0]},
        "steps": args.steps,
        "warmup_steps": args.warmup,
        "repeats": args.repeats,
        "machine": machine_before,
        "loadavg_after": machine_info()["loadavg"],
        "note": args.note,
        "table": table,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=1) + "\n")
    print("| async envs | env steps/s | vector steps/s | speed-up over 1 env |")
    print("|---|---|---|---|")
    for n, row in table.items():
        cells = (n, row["env_steps_per_s"], row["vector_steps_per_s"], row["speedup_over_one_env"])
        print("| " + " | ".join(map(str, cells)) + " |")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
