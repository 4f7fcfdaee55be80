"""The ``semloco`` command line.

semloco walk [--speed M/S] [--yaw-rate RAD/S] [--duration S] [--push-n N --push-at S]
             [--payload-kg KG] [--slope-deg DEG] [--friction MU] [--model PATH]
             [--seed K] [--json]
             [--controller TOML]
semloco bench perf [--duration S] [--speeds ...] [--json] [--out FILE]
semloco bench scenarios [--file TOML] [--duration S] [--only NAME ...] [--seed K] [--json] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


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
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=_run_walk)


def _run_walk(args) -> int:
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


def _add_sweep(bench) -> None:
    sw = bench.add_parser("sweep", help="safe-speed sweep: every class's course at fixed speeds")
    sw.add_argument("--terrains", nargs="+", default=None, help="classes (default: the whole catalogue)")
    sw.add_argument("--speeds", type=_finite("--speeds"), nargs="+", default=[0.5, 0.75, 1.0, 1.25, 1.5])
    sw.add_argument("--trials", type=int, default=5)
    sw.add_argument("--workers", type=int, default=1)
    sw.add_argument("--catalogue", type=Path, default=None, help="catalogue TOML (default: the shipped one)")
    sw.add_argument(
        "--write", action="store_true", help="store each class's max_safe_speed_mps in the catalogue"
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
    report = run_sweep(args.terrains, args.speeds, args.trials, args.workers, catalogue, progress)
    if args.write:
        write_max_safe_speeds(report, args.catalogue or data_path("envs") / "terrains.toml")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report) if args.json else format_sweep(report))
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="semloco", description=__doc__.split("\n")[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True)
    _add_walk(sub)
    _add_bench(sub)
    return parser


def _version() -> str:
    from semloco import __version__

    return f"semloco {__version__}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``semloco`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as err:  # bad input: say what, not where
        print(f"semloco {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"semloco {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
