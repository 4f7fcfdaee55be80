"""A front-camera frame of a reference commit's `MujocoCamera` against this checkout's, in one
process: CPU time per frame, RGB alone and RGB with labels, and whether the frames agree.

Run it from the repository with the project's venv python::

    python benchmarks/camera_frame_cost.py [--ref-tree build/ref-<sha>] [--steps 40]
                                           [--out build/camera-frame-cost.json]

The reference's ``src/semloco/sensors/camera.py`` is loaded as a module of its own beside this
checkout's (it needs nothing else of its tree), and both cameras are built as each tree's env
builds its front camera: the reference culling the terrain tiles, this checkout every geom and
site it draws. One env of this checkout (``make_terrain_env(trail="mixed_short")`` and
``make_field_env(field="road_around_deep_grass")``, 424×240, camera off) walks at 1 m/s with a
slow weave; after each step both cameras read the same instant, in turns (the order swapped
every step), three times each, timed by ``time.process_time`` (Mesa's threads included). Every
frame, RGB and labels, is compared.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

import semloco.envs as envs
from semloco.robot.a1 import FRONT_CAMERA
from semloco.sensors.camera import MujocoCamera

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import ROOT, checkout_sha, git, machine_info, write_report

ENVS = {
    "trail": ("make_terrain_env", {"trail": "mixed_short"}),
    "field": ("make_field_env", {"field": "road_around_deep_grass"}),
}


def reference_camera_class(ref_tree: Path):
    """The ``MujocoCamera`` of ``ref_tree``'s camera module, loaded under a name of its own."""
    spec = importlib.util.spec_from_file_location("ref_camera", ref_tree / "src/semloco/sensors/camera.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module.MujocoCamera


def cameras(env, ref_class) -> dict:
    """The reference's front camera and this checkout's, on ``env``'s world."""
    w, m = env.world, env.world.model
    w.paint_textures()
    common = dict(
        geom_labels=w.geom_labels, background_label=w.background_label(),
        hfield_versions=w.hfield_versions, samples=env.config.camera_samples,
    )  # fmt: skip
    size = env.config.image_size
    return {
        "ref": ref_class(m, env.robot.data, FRONT_CAMERA, *size, **common, cull_geoms=w.tile_geoms),
        "new": MujocoCamera(
            m, env.robot.data, FRONT_CAMERA, *size, **common,
            cull_geoms=np.flatnonzero(m.geom_group <= 2), cull_sites=np.flatnonzero(m.site_group <= 2),
        ),
    }  # fmt: skip


def walk(name: str, ref_class, steps: int) -> dict:
    """Both cameras after every step of a walk: CPU ms per frame and whether frames agreed."""
    maker, kwargs = ENVS[name]
    env = getattr(envs, maker)(**kwargs, camera=False)
    cpu_s = {(c, labels): [] for c in ("ref", "new") for labels in (False, True)}
    same = True
    try:
        env.reset(seed=0)
        cams = cameras(env, ref_class)
        for k in range(steps):
            *_, terminated, truncated, _ = env.step(np.array([1.0, 0.3 * np.sin(k / 5.0)], np.float32))
            if terminated or truncated:
                env.reset(seed=k)
            frames = {c: cam.read(labels=True) for c, cam in cams.items()}  # uploads, then compared
            same &= np.array_equal(frames["ref"].rgb, frames["new"].rgb)
            same &= np.array_equal(frames["ref"].labels, frames["new"].labels)
            for _ in range(3):
                for c in ("ref", "new") if k % 2 else ("new", "ref"):
                    for labels in (False, True):
                        c0 = time.process_time()
                        cams[c].read(labels=labels)
                        cpu_s[c, labels].append(time.process_time() - c0)
        for cam in cams.values():
            cam.close()
    finally:
        env.close()
    med = {f"{c}{'_labels' if labels else ''}": 1e3 * float(np.median(v)) for (c, labels), v in cpu_s.items()}
    return {
        "cpu_ms_median": med,
        "ratio_new_to_ref": {
            "rgb": med["new"] / med["ref"],
            "rgb_labels": med["new_labels"] / med["ref_labels"],
        },
        "frames_identical": bool(same),
        "steps": steps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ref-tree", type=Path, default=ROOT / "build" / "ref-5227cf5dc530")
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "camera-frame-cost.json")
    args = parser.parse_args()
    ref_class = reference_camera_class(args.ref_tree)
    report = {
        "command": ["python", *sys.argv],
        "ref_tree": str(args.ref_tree),
        "ref_sha": git(args.ref_tree, "rev-parse", "HEAD"),
        "new_sha": checkout_sha(ROOT),
        "machine": machine_info(),
        "envs": {},
    }
    for name in ENVS:
        report["envs"][name] = result = walk(name, ref_class, args.steps)
        print(f"{name}: {result}")
    report["loadavg_end"] = machine_info()["loadavg"]
    write_report(args.out, report)


if __name__ == "__main__":
    main()
