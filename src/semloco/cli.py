"""The ``semloco`` command line.

semloco walk [--speed M/S] [--yaw-rate RAD/S] [--duration S] [--push-n N --push-at S]
             [--payload-kg KG] [--slope-deg DEG] [--friction MU] [--model PATH]
             [--seed K] [--json]
             [--controller TOML]
semloco bench perf [--duration S] [--speeds ...] [--json] [--out FILE]
semloco bench sweep [--terrains ...] [--speeds ...] [--trials N] [--workers N | --ray [ADDRESS]]
                    [--learned CKPT] [--report DIR] [--write] [--json]
semloco bench wedges [--trail NAME] [--speeds ...] [--seeds N] [--workers N] [--report DIR] [--json]
semloco terrains [--json]
semloco render --trail NAME --out FILE.png [--x M] [--seed K] [--labels]
semloco bench scenarios [--file TOML] [--duration S] [--only NAME ...] [--seed K] [--json] [--out FILE]
semloco collect | teleop | data | offroad-sim | pretrain | train | speedmap | bench ablation | bench policy
        (the learning commands: see `semloco.cli_learn`)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


def _positive_int(name: str):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be ≥ 1, got {v}")
        return v

    return parse


def _finite(kind: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        return value

    return parse


def _add_walk(sub) -> None:
    p = sub.add_parser("walk", help="walk the simulated A1 headless under the MPC controller")
    p.add_argument("--speed", type=_finite("--speed"), default=1.0, help="forward speed (m/s)")
    p.add_argument("--yaw-rate", type=_finite("--yaw-rate"), default=0.0, help="turning rate (rad/s)")
    p.add_argument("--duration", type=_finite("--duration"), default=10.0, help="walking time (s)")
    p.add_argument(
        "--push-n",
        type=_finite("--push-n"),
        default=0.0,
        help="lateral push on the trunk (N, world +y) lasting 0.2 s",
    )
    p.add_argument("--push-at", type=_finite("--push-at"), default=5.0, help="push start (s into the walk)")
    p.add_argument("--payload-kg", type=_finite("--payload-kg"), default=0.0, help="mass added to the trunk")
    p.add_argument(
        "--slope-deg",
        type=_finite("--slope-deg"),
        default=0.0,
        help="a ramp up then down of this angle, starting 1 m ahead",
    )
    p.add_argument("--friction", type=_finite("--friction"), default=0.8, help="ground friction coefficient")
    p.add_argument("--model", type=Path, default=None, help="another A1 MJCF with the documented names")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument(
        "--controller",
        type=Path,
        default=None,
        help="controller gains TOML (see train/controller_gains.toml)",
    )
    p.add_argument(
        "--robot",
        default=None,
        help="udp://HOST:PORT: walk a robot behind UDP (the A1, or `semloco emulate`)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=_run_walk)


def _run_walk(args) -> int:
    if args.robot is not None:
        return _run_udp_walk(args)
    from semloco.config import load_toml
    from semloco.control import ControllerConfig
    from semloco.sim.scene import WalkSceneSpec
    from semloco.sim.walk import WalkConfig, run_walk

    controller = ControllerConfig()
    if args.controller is not None:
        controller = load_toml(ControllerConfig, args.controller, table="controller")

    scene = WalkSceneSpec(
        model_path=args.model, slope_deg=args.slope_deg, friction=args.friction, payload_kg=args.payload_kg
    )
    config = WalkConfig(
        speed_mps=args.speed,
        yaw_rate_radps=args.yaw_rate,
        duration_s=args.duration,
        push_n=args.push_n,
        push_at_s=args.push_at,
        scene=scene,
        seed=args.seed,
        controller=controller,
    )
    result = run_walk(config).to_dict()
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:>22s}: {value:.4g}" if isinstance(value, float) else f"{key:>22s}: {value}")
    return 0


def _run_udp_walk(args) -> int:
    from semloco.robot.udp.client import parse_robot_url
    from semloco.sim.udp_walk import UdpWalkConfig, run_udp_walk

    parse_robot_url(args.robot)  # a malformed URL fails before any socket is opened
    if args.push_n or args.payload_kg or args.slope_deg or args.model:
        raise ValueError("--push-n/--payload-kg/--slope-deg/--model act on a simulator; not with --robot")
    result = run_udp_walk(UdpWalkConfig(args.robot, args.speed, args.yaw_rate, args.duration))
    print(json.dumps(result) if args.json else json.dumps(result, indent=2))
    return 0 if result["error"] is None else 1


def _add_emulate(sub) -> None:
    p = sub.add_parser("emulate", help="serve a MuJoCo A1 on UDP, speaking the A1's low-level protocol")
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--trail", default=None, help="put the robot on this trail (default: flat ground)")
    p.add_argument("--latency-ms", type=_finite("--latency-ms"), default=0.0)
    p.add_argument("--drop", type=_finite("--drop"), default=0.0, help="probability of losing a state packet")
    p.add_argument("--duplicate", type=_finite("--duplicate"), default=0.0)
    p.add_argument("--reorder", type=_finite("--reorder"), default=0.0)
    p.add_argument("--corrupt", type=_finite("--corrupt"), default=0.0)
    p.add_argument(
        "--duration", type=_finite("--duration"), default=None, help="stop after this many seconds"
    )
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(run=_run_emulate)


def _run_emulate(args) -> int:
    import signal

    from semloco.sim.udp_emulator import A1Emulator, Faults

    # a plain `kill` ends the emulator like Ctrl-C does: through the finally below
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    faults = Faults(args.latency_ms / 1e3, args.drop, args.duplicate, args.reorder, args.corrupt)
    emu = A1Emulator(args.port, host=args.host, faults=faults, seed=args.seed, trail=args.trail)
    print(f"emulating an A1 on {emu.address[0]}:{emu.address[1]}", file=sys.stderr, flush=True)
    try:
        emu.serve(args.duration)
    finally:
        emu.close()
        print(f"received {emu.received}, rejected {emu.rejected}, sent {emu.sent}", file=sys.stderr)
    return 0


def _add_bench(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks")
    bench = p.add_subparsers(dest="bench", required=True)
    perf = bench.add_parser("perf", help="controller tick time, real-time factor, speed tracking")
    perf.add_argument("--duration", type=_finite("--duration"), default=10.0, help="walk per speed (s)")
    perf.add_argument("--speeds", type=_finite("--speeds"), nargs="+", default=[0.5, 0.8, 1.0, 1.25, 1.5])
    perf.add_argument(
        "--sim-dts",
        type=_finite("--sim-dts"),
        nargs="*",
        default=[0.0005, 0.00125],
        help="physics steps (s) to compare at 1 m/s",
    )
    perf.add_argument("--json", action="store_true", help="print one JSON object")
    perf.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    perf.set_defaults(run=_run_perf)
    scen = bench.add_parser("scenarios", help="acceptance walks: flat speeds, turning, push, payload, ramp")
    scen.add_argument("--file", type=Path, default=None, help="scenarios TOML (default: the shipped one)")
    scen.add_argument(
        "--duration",
        type=_finite("--duration"),
        default=None,
        help="override every scenario's walking time (s)",
    )
    scen.add_argument("--only", nargs="+", default=None, help="run only these scenarios")
    scen.add_argument("--seed", type=int, default=0)
    scen.add_argument("--json", action="store_true", help="print one JSON object")
    scen.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    scen.set_defaults(run=_run_scenarios)
    _add_sweep(bench)
    _add_wedges(bench)
    _add_looks(bench)
    _add_env_perf(bench)
    from semloco.cli_learn import add_learning_bench

    add_learning_bench(bench)


def _add_sweep(bench) -> None:
    sw = bench.add_parser("sweep", help="safe-speed sweep: every class's course at fixed speeds")
    sw.add_argument("--terrains", nargs="+", default=None, help="classes (default: the whole catalogue)")
    sw.add_argument("--speeds", type=_finite("--speeds"), nargs="+", default=[0.5, 0.75, 1.0, 1.25, 1.5])
    sw.add_argument("--trials", type=int, default=5)
    sw.add_argument("--workers", type=_positive_int("--workers"), default=1, help="local processes")
    sw.add_argument(
        "--ray",
        nargs="?",
        const="auto",
        default=None,
        metavar="ADDRESS",
        help="run the trials on a Ray cluster (default address: auto; 'local' starts one)",
    )
    sw.add_argument("--catalogue", type=Path, default=None, help="catalogue TOML (default: the shipped one)")
    sw.add_argument(
        "--write", action="store_true", help="store each class's max_safe_speed_mps in the catalogue"
    )
    sw.add_argument(
        "--swing-height",
        type=_finite("--swing-height"),
        default=None,
        help="override the selector's swing height (m) in every run (does SH matter?)",
    )
    sw.add_argument(
        "--learned",
        type=Path,
        default=None,
        help="speed-policy checkpoint: also walk each course with it and draw its mean speed",
    )
    sw.add_argument(
        "--report",
        type=Path,
        default=None,
        help="write sweep.json/.csv/.md/.png into this folder (runs/ inside: resume)",
    )
    sw.add_argument("--json", action="store_true")
    sw.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    sw.set_defaults(run=_run_sweep)


def _run_sweep(args) -> int:
    from semloco.bench.sweep import format_sweep, run_sweep, write_max_safe_speeds
    from semloco.resources import data_path

    def progress(r):
        verdict = "ok" if r["success"] else r["failure"]
        print(f"  {r['terrain']} {r['speed_mps']} m/s trial {r['trial']}: {verdict}", file=sys.stderr)

    catalogue = str(args.catalogue) if args.catalogue else None
    if args.write and args.swing_height is not None:
        raise ValueError("--write stores the selector's safe speeds; drop --swing-height to use it")
    if args.learned is not None:
        from semloco.perception.policy import SpeedPolicy

        SpeedPolicy.from_checkpoint(args.learned)  # a bad checkpoint fails before the sweep
    report = run_sweep(
        args.terrains,
        args.speeds,
        args.trials,
        args.workers,
        catalogue,
        progress,
        args.swing_height,
        run_dir=args.report / "runs" if args.report is not None else None,
        ray_address=args.ray,
    )
    if args.learned is not None:
        from semloco.bench.sweep import learned_speeds
        from semloco.bench.trail import progress_line

        report["learned"] = learned_speeds(
            str(args.learned),
            list(report["terrains"]),
            args.trials,
            args.workers,
            run_dir=args.report / "learned_runs" if args.report is not None else None,
            ray_address=args.ray,
            progress=progress_line,
        )
    if args.report is not None:
        from semloco.bench.sweep import write_sweep_report

        write_sweep_report(report, args.report)
    if args.write:
        write_max_safe_speeds(report, args.catalogue or data_path("envs") / "terrains.toml")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report) if args.json else format_sweep(report))
    return 0


def _add_wedges(bench) -> None:
    wd = bench.add_parser(
        "wedges", help="feet trapped by the height field, and failures, per 100 m at fixed speeds"
    )
    wd.add_argument("--trail", default="course_gravel", help="trail name, class name or TOML path")
    wd.add_argument("--speeds", type=_finite("--speeds"), nargs="+", default=[0.95])
    wd.add_argument("--seeds", type=_positive_int("--seeds"), default=3, help="terrain instances per speed")
    wd.add_argument("--workers", type=_positive_int("--workers"), default=1, help="local processes")
    wd.add_argument(
        "--report", type=Path, default=None, help="write wedges.json/.md here (runs/ inside: resume)"
    )
    wd.add_argument("--json", action="store_true")
    wd.set_defaults(run=_run_wedges)


def _run_wedges(args) -> int:
    from semloco.bench.wedges import format_wedges, run_wedge_bench

    def progress(r):
        print(
            f"  {r['speed_mps']:g} m/s seed {r['seed']}: {r['distance_m']:.0f} m, {r['wedges']} wedges, "
            f"{r['failures']} failures",
            file=sys.stderr,
        )

    report = run_wedge_bench(args.trail, args.speeds, args.seeds, args.workers, args.report, progress)
    print(json.dumps(report) if args.json else format_wedges(report))
    return 0


def _add_looks(bench) -> None:
    lk = bench.add_parser("looks", help="terrain classifier on camera crops, tested on unseen terrain seeds")
    lk.add_argument("--renders", type=int, default=200, help="renders per class (train + test)")
    lk.add_argument("--train-seeds", type=int, default=4)
    lk.add_argument("--test-seeds", type=int, default=2)
    lk.add_argument("--json", action="store_true")
    lk.set_defaults(run=_run_looks)


def _run_looks(args) -> int:
    from semloco.bench.looks import run_looks

    if args.renders < args.train_seeds + args.test_seeds:
        raise ValueError("--renders must be at least one per seed")
    report = run_looks(args.renders, args.train_seeds, args.test_seeds)
    if args.json:
        print(json.dumps(report))
    else:
        print(
            f"accuracy on unseen seeds: {report['accuracy']:.1%} "
            f"({report['train_renders']} train / {report['test_renders']} test renders)"
        )
        for name, acc in report["per_class_accuracy"].items():
            print(f"  {name:>12s}: {acc:.1%}")
    return 0


def _add_env_perf(bench) -> None:
    ep = bench.add_parser("env", help="env cost: skill-level step (control + camera), reset, build")
    ep.add_argument("--trail", default="paper_test_trail")
    ep.add_argument("--steps", type=int, default=30)
    ep.add_argument("--json", action="store_true")
    ep.set_defaults(run=_run_env_perf)


def _run_env_perf(args) -> int:
    from semloco.bench.env_perf import run_env_perf

    r = run_env_perf(args.trail, args.steps)
    if args.json:
        print(json.dumps(r))
    else:
        print(
            f"{r['trail']} ({r['trail_length_m']:.0f} m): step median {r['step_ms_median']:.1f} ms "
            f"(p90 {r['step_ms_p90']:.1f}), {r['realtime_factor']:.2f}x real time; reset max "
            f"{r['reset_s_max']:.3f} s; build {r['build_s']:.2f} s"
        )
    return 0


def _run_scenarios(args) -> int:
    from semloco.bench.scenarios import format_scenarios, load_scenarios, run_scenarios

    def progress(row):
        verdict = "pass" if row["passed"] else "FAIL " + "; ".join(row["failures"])
        print(f"  {row['name']}: {verdict}", file=sys.stderr)

    scenarios = load_scenarios(args.file, duration_s=args.duration)
    report = run_scenarios(scenarios, seed=args.seed, only=args.only, progress=progress)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report) if args.json else format_scenarios(report))
    return 0 if report["passed"] else 1


def _run_perf(args) -> int:
    from semloco.bench.perf import format_perf_table, run_perf

    report = run_perf(speeds_mps=args.speeds, duration_s=args.duration, sim_dts_s=args.sim_dts)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report) if args.json else format_perf_table(report))
    return 0


def _add_terrains(sub) -> None:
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


def _add_render(sub) -> None:
    p = sub.add_parser("render", help="render a chase view and the robot camera view side by side")
    p.add_argument("--trail", default="paper_test_trail", help="trail name, terrain name or TOML path")
    p.add_argument("--out", type=Path, required=True, help="PNG file to write")
    p.add_argument("--x", type=_finite("--x"), default=None, help="position along the trail (m)")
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="semloco", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True)
    _add_walk(sub)
    _add_bench(sub)
    _add_terrains(sub)
    _add_render(sub)
    _add_emulate(sub)
    from semloco.cli_learn import add_learning_commands

    add_learning_commands(sub)
    return parser


def _version() -> str:
    from semloco import __version__

    return f"semloco {__version__}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``semloco`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError, FileExistsError) as err:  # bad input: say what, not where
        print(f"semloco {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"semloco {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
