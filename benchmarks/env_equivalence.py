"""Do two semloco trees walk bit for bit alike? Every step's ``info`` and observation, hashed.

Run it from the repository with the project's venv python::

    python benchmarks/env_equivalence.py --ref 5227cf5 --checkpoint CKPT [--out FILE.json]

Each tree (the reference's worktree ``build/ref-<sha>``, made by `compare.py`, and this
checkout) runs the same walks in a fresh subprocess with its own ``src`` first on the path and
one BLAS / OpenMP thread (as the benchmarks' workers run):

- the trail benchmark's run (`semloco.bench.trail.run_one`) of Fixed-Slow, Fixed-Fast and the
  Oracle on ``mixed_short`` (seed 0): the stored result, wall time left out;
- the same policies stepping ``semloco/A1Terrain-v0`` (skill actions, no camera) inside
  ``RecoverFromFailures``: a SHA-256 over every step's ``info`` (sorted keys, floats by
  ``repr``) and ``proprio`` bytes;
- the field benchmark's run (`semloco.bench.field.run_one`) of ``navigator:CKPT`` on
  ``road_around_deep_grass`` (seed 0) and the same walk stepped by hand in
  ``semloco/A1Field-v0``, hashing ``info``, ``proprio``, ``goal`` and the camera ``image``.

The report says, walk by walk, whether the two trees agree, and where they first differ; a
result field only one tree writes (a new key) is listed and does not count as a difference.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TRAIL_POLICIES = ("fixed-slow", "fixed-fast", "oracle")
TRAIL = "mixed_short"
FIELD = "road_around_deep_grass"
STEP_LIMIT = 400
# info keys that hold wall-clock or link statistics, not the walk
UNTIMED = ("wall_s",)
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _canon(value):
    """``value`` as plain JSON whose floats keep every bit (``repr``)."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): _canon(v) for k, v in sorted(value.items())}
    if isinstance(value, list | tuple):
        return [_canon(v) for v in value]
    if isinstance(value, np.ndarray):
        return hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    return value


def _step_digests(env, policy, steps: int) -> list[str]:
    """The running digest after each step of ``policy`` on ``env`` (seed 0)."""
    obs, info = env.reset(seed=0)
    policy.reset(env)
    h = hashlib.sha256(json.dumps(_canon([obs, info])).encode())
    digests = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        h.update(json.dumps(_canon([obs, reward, terminated, truncated, info])).encode())
        digests.append(h.hexdigest()[:16])
        if terminated or truncated:
            break
    return digests


def walk_here(checkpoint: str) -> dict:
    """Every walk of the module docstring in this interpreter's semloco."""
    import gymnasium as gym

    import semloco  # noqa: F401  (registers the env ids)
    from semloco.bench import field as field_bench
    from semloco.bench import trail as trail_bench
    from semloco.envs.wrappers import RecoverFromFailures
    from semloco.policies import make_policy

    out: dict = {}
    for name in TRAIL_POLICIES:
        res = trail_bench.run_one(trail_bench.TrailRun(name, TRAIL, 0)).to_json()
        out[f"trail_bench/{name}"] = _canon({k: v for k, v in res.items() if k not in UNTIMED})
        env = RecoverFromFailures(
            gym.make("semloco/A1Terrain-v0", trail=TRAIL, action_mode="skill", camera=False),
            max_failures=50,
        )
        try:
            out[f"trail_steps/{name}"] = _step_digests(env, make_policy(name), STEP_LIMIT)
        finally:
            env.close()
    spec = f"navigator:{checkpoint}"
    res = field_bench.run_one(field_bench.FieldRun(spec, FIELD, 0)).to_json()
    out["field_bench/navigator"] = _canon({k: v for k, v in res.items() if k not in UNTIMED})
    policy = make_policy(spec)
    size = tuple(getattr(getattr(policy, "speed_fn", None), "image_size", (424, 240)))
    env = gym.make("semloco/A1Field-v0", field=FIELD, action_mode="skill", image_size=size)
    try:
        out["field_steps/navigator"] = _step_digests(env, policy, STEP_LIMIT)
    finally:
        env.close()
    return out


def run_tree(tree: Path, checkpoint: str) -> dict:
    """`walk_here` in a subprocess whose semloco is ``tree``'s."""
    # one BLAS / OpenMP thread, as the benchmarks' worker processes run (`semloco.bench.procs`):
    # the controller no longer limits the whole process, so a learned policy's torch would
    # otherwise reduce in another order on several threads
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), **SINGLE_THREADED}
    cmd = [sys.executable, __file__, "--walk-here", "--checkpoint", checkpoint]
    done = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{tree}: walks failed:\n{done.stderr[-4000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def compare(old: dict, new: dict) -> dict:
    """Walk by walk: equal, or the first differing step / key."""
    rows = {}
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            rows[key] = {"equal": True, "steps": len(a) if isinstance(a, list) else None}
        elif isinstance(a, list) and isinstance(b, list):
            first = next(
                (i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b))
            )
            rows[key] = {"equal": False, "first_differing_step": first, "steps": [len(a), len(b)]}
        elif isinstance(a, dict) and isinstance(b, dict):
            # a key one tree's results have and the other's lack (a new field) is no difference
            # in the walk: it is listed, and the shared keys decide
            keys = sorted(k for k in set(a) & set(b) if a[k] != b[k])
            rows[key] = {"equal": not keys, "differing_keys": keys, "only_old": sorted(set(a) - set(b)),
                         "only_new": sorted(set(b) - set(a))}  # fmt: skip
        else:
            rows[key] = {"equal": False, "old": a is not None, "new": b is not None}
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", default="5227cf5")
    parser.add_argument("--checkpoint", required=True, help="a speed-policy checkpoint for the navigator")
    parser.add_argument("--out", default="build/env-equivalence.json")
    parser.add_argument(
        "--ref-walks",
        help="the reference's walks stored by an earlier run (JSON); walked and stored when missing",
    )
    parser.add_argument("--walk-here", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    checkpoint = str(Path(args.checkpoint).resolve())
    if args.walk_here:
        print(json.dumps(walk_here(checkpoint)))
        return
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from compare import checkout_sha, ref_worktree, resolve_ref

    ref_sha = resolve_ref(ROOT, args.ref)
    stored = Path(args.ref_walks) if args.ref_walks else None
    if stored is not None and stored.is_file():
        old = json.loads(stored.read_text())
    else:
        old = run_tree(ref_worktree(ROOT, ref_sha, ROOT / "build"), checkpoint)
        if stored is not None:
            stored.write_text(json.dumps(old) + "\n")
    new = run_tree(ROOT, checkpoint)
    rows = compare(old, new)
    report = {
        "what": "bit-for-bit equivalence of walks: every step's info and observation hashed",
        "command": f"python benchmarks/env_equivalence.py --ref {args.ref} --checkpoint CKPT",
        "ref_commit": ref_sha[:7],
        "new_commit": checkout_sha(ROOT),
        "all_equal": all(r["equal"] for r in rows.values()),
        "walks": rows,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
