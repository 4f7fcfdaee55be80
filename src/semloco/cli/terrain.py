"""``semloco terrains`` and ``semloco render``: the terrain catalogue, and pictures of a trail.

semloco terrains [--catalogue TOML] [--json]
semloco render --trail NAME --out FILE.png [--x M] [--seed K] [--labels]
"""

from __future__ import annotations

import json
from pathlib import Path

from semloco.cli.args import finite


def add_terrains(sub) -> None:
    """Add ``semloco terrains``."""
    p = sub.add_parser("terrains", help="list the terrain catalogue")
    p.add_argument("--catalogue", type=Path, default=None, help="catalogue TOML (default: the shipped one)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=_run_terrains)


def _run_terrains(args) -> int:
    import dataclasses

    from semloco.terrain import RUGD_CLASSES, load_catalogue

    catalogue = load_catalogue(args.catalogue)
    if args.json:
        print(json.dumps({name: dataclasses.asdict(c) for name, c in catalogue.items()}))
        return 0
    print("| terrain | RUGD | friction | bumps (m) | bump wavelength (m) | layer (m) | max safe (m/s) |")
    print("|---|---|---|---|---|---|---|")
    for name, c in catalogue.items():
        rugd = f"{c.rugd_id} {RUGD_CLASSES[c.rugd_id][0]}"
        print(
            f"| {name} | {rugd} | {c.friction:g} | {c.roughness_m:g} | {c.roughness_wavelength_m:g} | "
            f"{c.layer_height_m:g} | {c.max_safe_speed_mps:g} |"
        )
    return 0


def add_render(sub) -> None:
    """Add ``semloco render``."""
    p = sub.add_parser("render", help="render a chase view and the robot camera view side by side")
    p.add_argument("--trail", default="paper_test_trail", help="trail name, terrain name or TOML path")
    p.add_argument("--out", type=Path, required=True, help="PNG file to write")
    p.add_argument("--x", type=finite("--x"), default=None, help="position along the trail (m)")
    p.add_argument("--seed", type=int, default=0, help="terrain seed")
    p.add_argument("--labels", action="store_true", help="add the RUGD label image of the robot camera")
    p.set_defaults(run=_run_render)


def _run_render(args) -> int:
    import numpy as np

    from semloco.envs import A1TerrainEnv
    from semloco.imageio import write_png
    from semloco.sensors import MujocoCamera
    from semloco.terrain import colorize_labels

    if args.out.suffix.lower() != ".png":
        raise ValueError(f"--out must be a .png file, got {args.out}")
    env = A1TerrainEnv(trail=args.trail, terrain_seed=args.seed)
    try:
        options = {"x_m": args.x} if args.x is not None else None
        env.reset(seed=args.seed, options=options)
        front = env.camera.read(labels=args.labels)
        chase = MujocoCamera(
            env.world.model,
            env.robot.data,
            "chase",
            front.rgb.shape[1],
            front.rgb.shape[0],
            hfield_versions=env.world.hfield_versions,
        )
        panels = [chase.read().rgb, front.rgb]
        if args.labels:
            panels.append(colorize_labels(front.labels))
        chase.close()
    finally:
        env.close()
    path = write_png(args.out, np.concatenate(panels, axis=1))
    print(f"wrote {path}")
    return 0
