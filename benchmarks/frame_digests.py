"""Do two semloco trees render the same frames? Every step's image (and labels), hashed.

Run it from the repository with the project's venv python::

    python benchmarks/frame_digests.py --ref 5227cf5 [--steps 60] [--out build/frame-digests.json]

Each tree (the reference's worktree ``build/ref-<sha>``, made by `compare.py`, and this
checkout) walks in a fresh subprocess with its own ``src`` first on the path:
``semloco/A1Terrain-v0`` on paper_test_trail (424×240 camera, RUGD labels on) at 1 m/s with a
slow weave, and ``semloco/A1Field-v0`` on road_around_deep_grass turning both ways; each step's
SHA-256 covers the image, the labels, the proprioception and ``info`` (floats by ``repr``).
The report says, walk by walk, whether the trees agree and at which step they first differ.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, Tree, machine_info, ref_worktree, resolve_ref, tree_env, write_report

WALKS = {
    "trail": ("semloco/A1Terrain-v0", {"trail": "paper_test_trail", "segmentation": True}),
    "field": ("semloco/A1Field-v0", {"field": "road_around_deep_grass", "segmentation": True}),
}

_WALK = """
import hashlib, json, sys
import gymnasium as gym
import numpy as np
import semloco

def canon(value):
    if isinstance(value, dict):
        return {str(k): canon(v) for k, v in sorted(value.items())}
    if isinstance(value, list | tuple):
        return [canon(v) for v in value]
    if isinstance(value, np.ndarray):
        return hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    return value

env_id, kwargs, steps = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3])
env = gym.make(env_id, **kwargs)
digests = []
try:
    obs, info = env.reset(seed=0)
    for k in range(steps):
        turn = 0.3 * np.sin(k / 5.0)
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, turn], np.float32))
        h = hashlib.sha256(obs["image"].tobytes())
        h.update(obs["proprio"].tobytes())
        h.update(json.dumps(canon(info), sort_keys=True).encode())
        h.update(repr((reward, terminated, truncated)).encode())
        digests.append(h.hexdigest())
        if terminated or truncated:
            break
finally:
    env.close()
print(json.dumps(digests))
"""


def walk_digests(python: str, tree: Tree, walk: str, steps: int) -> list[str]:
    """The per-step digests of ``walk`` in ``tree`` (a fresh subprocess)."""
    env_id, kwargs = WALKS[walk]
    done = subprocess.run(
        [python, "-c", _WALK, env_id, json.dumps(kwargs), str(steps)],
        capture_output=True, text=True, env=tree_env(tree), cwd=tree.root,
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"{tree.label} tree, {walk}: exit {done.returncode}\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref", default="5227cf5")
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--out", type=Path, default=Path("build/frame-digests.json"))
    args = parser.parse_args()
    sha = resolve_ref(ROOT, args.ref)
    old = Tree("old", ref_worktree(ROOT, sha, ROOT / "build"), sha)
    new = Tree("new", ROOT, "HEAD")
    walks = {}
    for walk in WALKS:
        a, b = (walk_digests(args.python, t, walk, args.steps) for t in (old, new))
        first = next((k for k, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), None)
        same = first is None and len(a) == len(b)
        walks[walk] = {"steps": [len(a), len(b)], "identical": same, "first_difference": first}
        print(f"{walk}: {'identical' if same else f'differ at step {first}'} ({len(a)}, {len(b)} steps)")
    report = {"command": ["python", *sys.argv], "ref": args.ref, "ref_sha": sha, "machine": machine_info()}
    write_report(args.out, {**report, "walks": walks})
    if not all(w["identical"] for w in walks.values()):
        sys.exit(1)


if __name__ == "__main__":
    main()
