"""``semloco terrains`` and ``semloco render``: the terrain catalogue, and pictures of a trail
or a field.

semloco terrains [--catalogue TOML] [--json]
semloco render --trail NAME --out FILE.png [--x M] [--seed K] [--labels]
semloco render --field NAME --out FILE.png [--x M --y M] [--heading-deg D] [--seed K] [--labels]
"""

from __future__ import annotations

import json
from pathlib import Path

from semloco.cli.args import add_looks_option, finite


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
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--trail", default=None, help="trail name, terrain name or TOML path (default: paper_test_trail)"
    )
    where.add_argument(
        "--field",
        default=None,
        help="field name or TOML path: draw its map and the camera views (PNG and SVG)",
    )
    p.add_argument("--out", type=Path, required=True, help="PNG file to write")
    p.add_argument(
        "--x", type=finite("--x"), default=None, help="position along the trail, or x on the field (m)"
    )
    p.add_argument("--y", type=finite("--y"), default=None, help="y on the field (m; default: the start's)")
    p.add_argument(
        "--heading-deg",
        type=finite("--heading-deg"),
        default=None,
        help="heading on the field (default: the start's)",
    )
    p.add_argument("--seed", type=int, default=0, help="terrain seed")
    p.add_argument("--labels", action="store_true", help="add the RUGD label image of the robot camera")
    add_looks_option(p)
    p.add_argument(
        "--contact-sheet",
        action="store_true",
        help="instead: a figure of the robot camera's view of every class under the plain look, "
        "three training looks and three held-out looks (PNG and SVG at --out)",
    )
    p.set_defaults(run=_run_render)


def _run_render(args) -> int:
    import numpy as np

    from semloco.envs import make_terrain_env
    from semloco.imageio import write_png
    from semloco.sensors import MujocoCamera
    from semloco.terrain import colorize_labels

    if args.out.suffix.lower() != ".png":
        raise ValueError(f"--out must be a .png file, got {args.out}")
    if args.contact_sheet:
        return _render_contact_sheet(args)
    if args.field is not None:
        return _render_field(args)
    if args.y is not None or args.heading_deg is not None:
        raise ValueError("--y and --heading-deg place the robot on a field: give --field")
    env = make_terrain_env(trail=args.trail or "paper_test_trail", terrain_seed=args.seed, looks=args.looks)
    try:
        options = {"x_m": args.x} if args.x is not None else None
        env.reset(seed=args.seed, options=options)
        front = env.backend.frame(labels=args.labels)  # as the camera delivers it
        lit = env.world.look is not None
        chase = MujocoCamera(
            env.world.model,
            env.robot.data,
            "chase",
            front.rgb.shape[1],
            front.rgb.shape[0],
            hfield_versions=env.world.hfield_versions,
            shadows=bool(env.world.model.vis.quality.shadowsize),
            fog=lit,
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


def _render_contact_sheet(args) -> int:
    """``semloco render --contact-sheet``: every class under several looks (PNG and SVG)."""
    from semloco.bench.figures import contact_sheet_figure, save_figure
    from semloco.bench.looks import contact_sheet_frames

    if args.field is not None or args.trail is not None or args.x is not None:
        raise ValueError("--contact-sheet renders every class's course itself: drop --trail, --field and --x")
    frames, titles = contact_sheet_frames()
    fig = contact_sheet_figure(
        frames, titles, "the robot camera under the plain, training and held-out looks"
    )
    png, svg = save_figure(fig, args.out)
    print(f"wrote {png} and {svg}")
    return 0


def _render_field(args) -> int:
    """``semloco render --field``: the field's map, and the chase and robot camera views of the
    A1 standing at the start (or at ``--x``/``--y``/``--heading-deg``)."""
    import math

    from semloco.bench.figures import save_figure
    from semloco.bench.figures.fields import field_map_figure
    from semloco.envs.looks import draw_look
    from semloco.robot import MujocoRobot
    from semloco.robot.a1 import FRONT_CAMERA, PLACE_HEIGHT_M
    from semloco.sensors import MujocoCamera
    from semloco.sensors.imaging import CameraImaging
    from semloco.terrain import colorize_labels, load_catalogue
    from semloco.terrain.field import load_field
    from semloco.terrain.layouts import FieldLayout
    from semloco.terrain.world import TiledWorld

    catalogue = load_catalogue()
    field = load_field(args.field, catalogue)
    x = field.start_xy_m[0] if args.x is None else args.x
    y = field.start_xy_m[1] if args.y is None else args.y
    if not field.contains(x, y, margin_m=0.5):
        raise ValueError(
            f"--x {x} --y {y} must lie 0.5 m inside field {field.name!r} (size {field.size_m} m)"
        )
    yaw = field.start_heading_rad if args.heading_deg is None else math.radians(args.heading_deg)
    look, imaging = draw_look(args.looks, args.seed)
    world = TiledWorld(FieldLayout(field, catalogue, args.seed), look=look)
    world.reset(x, y)
    robot = MujocoRobot(world.model)
    quat = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    robot.reset(base_pos_m=(x, y, world.stand_height_m(x, y) + PLACE_HEIGHT_M), base_quat_wxyz=quat)
    views = []
    for name, title in (("chase", "chase view"), (FRONT_CAMERA, "robot camera")):
        camera = MujocoCamera(
            world.model, robot.data, name, geom_labels=world.geom_labels,
            background_label=world.background_label(), hfield_versions=world.hfield_versions,
            shadows=bool(world.model.vis.quality.shadowsize), fog=look is not None,
        )  # fmt: skip
        try:
            frame = camera.read(labels=args.labels and name == FRONT_CAMERA)
        finally:
            camera.close()
        if imaging is not None and name == FRONT_CAMERA:  # as the camera delivers it, standing
            frame.rgb = CameraImaging(imaging).still(frame.rgb)
        views.append((title, frame.rgb))
        if frame.labels is not None:
            views.append(("RUGD labels", colorize_labels(frame.labels)))
    fig = field_map_figure(field, views=views)
    png, svg = save_figure(fig, args.out)
    print(f"wrote {png} and {svg}")
    return 0
