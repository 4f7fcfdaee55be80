"""Do two semloco trees render the same frames? Every step's image (and labels), hashed.

Run it from the repository with the project's venv python::

    python benchmarks/frame_digests.py --ref 5227cf5 [--ref-tree PATH] [--steps 200]
                                       [--solver proxqp] [--out build/frame-digests.json]

Each tree (the reference's worktree ``build/ref-<sha>``, made by `compare.py`, and this
checkout) walks in a fresh subprocess with its own ``src`` first on the path:
``semloco/A1Terrain-v0`` on paper_test_trail (424×240 camera, RUGD labels on) at 1 m/s with a
slow weave, and ``semloco/A1Field-v0`` on road_around_deep_grass turning both ways; each step's
frame (image and labels) is hashed (SHA-256), and so are its proprioception, reward and ends,
and each ``info`` entry (floats by ``repr``); an episode's end starts the next (seeded by the
step). ``info`` is compared over the keys both trees write, those one tree alone writes listed.
This checkout walks on ``--solver`` (ProxQP, the reference's stance-QP solver, with which it
walks as the reference does; its default, DAQP, walks another path).
The report says, walk by walk, whether the trees agree and at which step they first differ.
"""

from __future__ import annotations

import argparse
import inspect
import json
import subprocess
import sys
from pathlib import Path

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
from env_equivalence import _canon

WALKS = {
    "trail": ("semloco/A1Terrain-v0", {"trail": "paper_test_trail", "segmentation": True}),
    "field": ("semloco/A1Field-v0", {"field": "road_around_deep_grass", "segmentation": True}),
}

# the child hashes info values as env_equivalence does: its `_canon`, by source, first
_WALK = (
    inspect.getsource(_canon)
    + """
import hashlib, json, sys
import gymnasium as gym
import numpy as np
import semloco

env_id, kwargs, steps, solver = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
if solver != "default":  # the stance-QP solver named (a tree with a choice of solvers)
    from semloco.control import ControllerConfig, MpcConfig
    from semloco.envs import EnvTiming
    dt_s = EnvTiming().control_dt_s
    kwargs["controller_config"] = ControllerConfig(control_dt_s=dt_s, mpc=MpcConfig(solver=solver))
env = gym.make(env_id, **kwargs)
def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()

digests = []
try:
    obs, info = env.reset(seed=0)
    for k in range(steps):
        turn = 0.3 * np.sin(k / 5.0)
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, turn], np.float32))
        labels = info.pop("labels")
        digests.append({
            "frame": sha(obs["image"].tobytes() + labels.tobytes()),
            "proprio": sha(obs["proprio"].tobytes()),
            "step": repr((reward, terminated, truncated)),
            "info": {key: sha(json.dumps(_canon(v), sort_keys=True).encode()) for key, v in info.items()},
        })
        if terminated or truncated:
            obs, info = env.reset(seed=k + 1)
finally:
    env.close()
print(json.dumps(digests))
"""
)


def walk_digests(python: str, tree: Tree, walk: str, steps: int, solver: str) -> list[str]:
    """The per-step digests of ``walk`` in ``tree`` (a fresh subprocess; ``solver``: the
    stance-QP solver, or "default")."""
    env_id, kwargs = WALKS[walk]
    done = subprocess.run(
        [python, "-c", _WALK, env_id, json.dumps(kwargs), str(steps), solver],
        capture_output=True, text=True, env=tree_env(tree), cwd=tree.root,
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"{tree.label} tree, {walk}: exit {done.returncode}\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def compare_walks(a: list[dict], b: list[dict]) -> dict:
    """Step by step: the first step whose frame (image and labels) differs, and the first whose
    proprioception, reward, ends or ``info`` (over the keys both trees write) differ."""
    first_frame = next(
        (k for k, (x, y) in enumerate(zip(a, b, strict=False)) if x["frame"] != y["frame"]), None
    )
    shared = set(a[0]["info"]) & set(b[0]["info"]) if a and b else set()

    def rest(step: dict) -> tuple:
        return step["proprio"], step["step"], {key: step["info"][key] for key in shared}

    first_other = next((k for k, (x, y) in enumerate(zip(a, b, strict=False)) if rest(x) != rest(y)), None)
    return {
        "steps": [len(a), len(b)],
        "frames_identical": first_frame is None and len(a) == len(b),
        "first_frame_difference": first_frame,
        "rest_identical": first_other is None and len(a) == len(b),
        "first_other_difference": first_other,
        "info_keys_only_old": sorted(set(a[0]["info"]) - shared) if a else [],
        "info_keys_only_new": sorted(set(b[0]["info"]) - shared) if b else [],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default="5227cf5")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument(
        "--solver",
        default="proxqp",
        help="this checkout's stance-QP solver: the reference's (default), or 'default'",
    )
    parser.add_argument("--ref-tree", type=Path, help="a checkout of REF (default: build/ref-<sha>, made)")
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--out", type=Path, default=Path("build/frame-digests.json"))
    args = parser.parse_args()
    sha = resolve_ref(ROOT, args.ref)
    old = Tree(
        "old", args.ref_tree.resolve() if args.ref_tree else ref_worktree(ROOT, sha, ROOT / "build"), sha
    )
    new = Tree("new", ROOT, "HEAD")
    for tree in (old, new):
        check_import(args.python, tree)  # each tree's digests from its own code
    walks = {}
    for walk in WALKS:
        a = walk_digests(args.python, old, walk, args.steps, "default")
        b = walk_digests(args.python, new, walk, args.steps, args.solver)
        walks[walk] = compare_walks(a, b)
        print(f"{walk}: {walks[walk]}")
    report = {"command": ["python", *sys.argv], "ref": args.ref, "ref_sha": sha}
    report["new_sha"], report["solver"] = checkout_sha(ROOT), args.solver
    report["machine"] = machine_info()
    write_report(args.out, {**report, "walks": walks})
    if not all(w["frames_identical"] and w["rest_identical"] for w in walks.values()):
        sys.exit(1)


if __name__ == "__main__":
    main()
