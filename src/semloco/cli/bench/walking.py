"""The walking benchmarks: controller cost, acceptance walks, safe speeds, wedges, env cost, trails.

semloco bench perf [--duration S] [--speeds ...] [--sim-dts ...] [--json] [--profile P] [--out FILE]
                   (--out FILE.json: also FILE_tracking.png/.svg and FILE_timing.png/.svg)
semloco bench scenarios [--file TOML] [--duration S] [--only NAME ...] [--seed K] [--json] [--profile P]
                        [--out FILE]
semloco bench sweep [--terrains ...] [--speeds ...] [--trials N] [--distance M]
                    [--workers N | --ray [ADDRESS]] [--learned CKPT] [--report DIR] [--write] [--json]
semloco bench wedges [--trail NAME] [--speeds ...] [--seeds N] [--workers N] [--report DIR] [--json]
semloco bench env [--trail NAME] [--steps N] [--resets N] [--no-camera] [--json]
semloco bench udp [--duration S] [--speed V] [--drop P] [--latency-ms MS] [--json] [--profile P] [--out FILE]
semloco bench trail [--policies P,P,...] [--trail NAME] [--repeats N] [--workers N | --ray [ADDRESS]]
                    [--out DIR] [--max-failures N] [--json]
semloco bench unseen [--policies P,P,...] [--trails NAME ...] [--repeats N] [--workers N | --ray [ADDRESS]]
                     [--out DIR] [--json]
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

from semloco.bench.report import write_json
from semloco.bench.steering import SWEEP_STEERING
from semloco.cli import args as cli_args
from semloco.cli.args import (
    add_looks_option,
    add_profile_option,
    finite,
    policy_list,
    positive_float,
    positive_int,
)


def add_perf(bench) -> None:
    """Add ``semloco bench perf``."""
    perf = bench.add_parser("perf", help="controller tick time, real-time factor, speed tracking")
    perf.add_argument("--duration", type=finite("--duration"), default=10.0, help="walk per speed (s)")
    perf.add_argument("--speeds", type=finite("--speeds"), nargs="+", default=[0.5, 0.8, 1.0, 1.25, 1.5])
    perf.add_argument(
        "--sim-dts",
        type=finite("--sim-dts"),
        nargs="*",
        default=[0.0005, 0.00125],
        help="physics steps (s) to compare at 1 m/s",
    )
    perf.add_argument("--json", action="store_true", help="print one JSON object")
    perf.add_argument(
        "--out",
        type=Path,
        default=None,
        help="also write the JSON report here, and its figures beside it (NAME_tracking, NAME_timing)",
    )
    add_profile_option(perf)
    perf.set_defaults(run=_run_perf)


def _run_perf(args) -> int:
    from semloco.bench.perf import format_perf_table, run_perf, write_perf_figures

    report = run_perf(
        speeds_mps=args.speeds, duration_s=args.duration, sim_dts_s=args.sim_dts, profile=args.profile
    )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, report)
        write_perf_figures(report, args.out)
    print(json.dumps(report) if args.json else format_perf_table(report))
    return 0


def add_scenarios(bench) -> None:
    """Add ``semloco bench scenarios``."""
    scen = bench.add_parser("scenarios", help="acceptance walks: flat speeds, turning, push, payload, ramp")
    scen.add_argument("--file", type=Path, default=None, help="scenarios TOML (default: the shipped one)")
    scen.add_argument(
        "--duration",
        type=finite("--duration"),
        default=None,
        help="override every scenario's walking time (s)",
    )
    scen.add_argument("--only", nargs="+", default=None, help="run only these scenarios")
    scen.add_argument("--seed", type=int, default=0)
    scen.add_argument("--json", action="store_true", help="print one JSON object")
    scen.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    add_profile_option(scen)
    scen.set_defaults(run=_run_scenarios)


def _run_scenarios(args) -> int:
    from semloco.bench.scenarios import format_scenarios, load_scenarios, run_scenarios

    def progress(row):
        verdict = "pass" if row["passed"] else "FAIL " + "; ".join(row["failures"])
        print(f"  {row['name']}: {verdict}", file=sys.stderr)

    scenarios = load_scenarios(args.file, duration_s=args.duration)
    report = run_scenarios(scenarios, seed=args.seed, only=args.only, progress=progress, profile=args.profile)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, report)
    print(json.dumps(report) if args.json else format_scenarios(report))
    return 0 if report["passed"] else 1


def add_sweep(bench) -> None:
    """Add ``semloco bench sweep``."""
    sw = bench.add_parser("sweep", help="safe-speed sweep: every class's course at fixed speeds")
    sw.add_argument("--terrains", nargs="+", default=None, help="classes (default: the whole catalogue)")
    sw.add_argument("--speeds", type=finite("--speeds"), nargs="+", default=[0.5, 0.75, 1.0, 1.25, 1.5])
    sw.add_argument("--trials", type=int, default=5)
    sw.add_argument(
        "--distance",
        type=finite("--distance"),
        default=None,
        metavar="M",
        help="long-course cells: M metres of the class per cell, over the trials (fresh terrain each), "
        "the robot put back after every failure; reports failures per 100 m with an exact 95 %% "
        "interval and the chance that five 15 m trials all succeed",
    )
    sw.add_argument("--workers", type=positive_int("--workers"), default=1, help="local processes")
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
        type=finite("--swing-height"),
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
        help="write sweep.json/.csv/.md and the figure sweep.png/.svg here (runs/ inside: resume)",
    )
    sw.add_argument("--json", action="store_true")
    sw.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    sw.add_argument(
        "--steering",
        choices=SWEEP_STEERING,
        default="operator",
        help="who steers each trial: 'operator' (as in the paper, a person: the trail benchmarks' "
        "law on the true pose) or 'none' (no yaw command: the heading wanders with every push)",
    )
    add_profile_option(sw)
    cli_args.add_controller_option(sw)
    sw.set_defaults(run=_run_sweep)


def _run_sweep(args) -> int:
    from semloco.bench.sweep import run_sweep, write_max_safe_speeds
    from semloco.bench.sweep_report import format_sweep
    from semloco.resources import data_path

    def progress(r):
        verdict = "ok" if r.success else r.failure
        print(f"  {r.terrain} {r.speed_mps} m/s trial {r.trial}: {verdict}", file=sys.stderr)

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
        profile=args.profile,
        controller_config=cli_args.controller_from_toml(args.controller),
        distance_m=args.distance,
        steering=args.steering,
        inline=False,  # every trial in a fresh process, as `semloco.bench.procs` makes it
    )
    if args.learned is not None:
        from semloco.bench.sweep import learned_speeds
        from semloco.bench.trail import progress_line

        learned = learned_speeds(
            str(args.learned),
            list(report.terrains),
            args.trials,
            args.workers,
            run_dir=args.report / "learned_runs" if args.report is not None else None,
            ray_address=args.ray,
            progress=progress_line,
            profile=args.profile,
        )
        report = replace(report, learned=learned)  # reports are frozen
    if args.report is not None:
        from semloco.bench.sweep_report import write_sweep_report

        write_sweep_report(report, args.report)
    if args.write:
        write_max_safe_speeds(report, args.catalogue or data_path("envs") / "terrains.toml")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, report.to_json())
    print(json.dumps(report.to_json()) if args.json else format_sweep(report))
    return 0


def add_wedges(bench) -> None:
    """Add ``semloco bench wedges``."""
    from semloco.terrain.foot_ground import DEFAULT_FOOT_CONTACT, FOOT_CONTACT_MODES

    wd = bench.add_parser(
        "wedges", help="feet trapped by the height field, and failures, per 100 m at fixed speeds"
    )
    wd.add_argument("--trail", default="course_gravel", help="trail name, class name or TOML path")
    wd.add_argument("--speeds", type=finite("--speeds"), nargs="+", default=[0.95])
    wd.add_argument("--seeds", type=positive_int("--seeds"), default=3, help="terrain instances per speed")
    wd.add_argument("--workers", type=positive_int("--workers"), default=1, help="local processes")
    wd.add_argument(
        "--report", type=Path, default=None, help="write wedges.json/.md here (runs/ inside: resume)"
    )
    wd.add_argument("--json", action="store_true")
    wd.add_argument(
        "--foot-contact",
        choices=FOOT_CONTACT_MODES,
        default=DEFAULT_FOOT_CONTACT,
        help="what the feet stand on: the height field's prisms, or plates on the continuous "
        "ground surface (default: %(default)s)",
    )
    wd.add_argument("--catalogue", default=None, help="terrain catalogue TOML (default: the shipped one)")
    add_profile_option(wd)
    cli_args.add_controller_option(wd)
    wd.set_defaults(run=_run_wedges)


def _run_wedges(args) -> int:
    from semloco.bench.wedges import format_wedges, run_wedge_bench

    def progress(r):
        print(
            f"  {r.speed_mps:g} m/s seed {r.seed}: {r.distance_m:.0f} m, {r.wedges} wedges, "
            f"{r.failures} failures",
            file=sys.stderr,
        )

    report = run_wedge_bench(
        args.trail,
        args.speeds,
        args.seeds,
        args.workers,
        args.report,
        progress,
        profile=args.profile,
        foot_contact=args.foot_contact,
        catalogue_path=args.catalogue,
        controller_config=cli_args.controller_from_toml(args.controller),
    )
    print(json.dumps(report.to_json()) if args.json else format_wedges(report))
    return 0


def add_udp(bench) -> None:
    """Add ``semloco bench udp``."""
    p = bench.add_parser("udp", help="UDP link in real time: loop rate, jitter, packets, vs an emulated A1")
    p.add_argument("--duration", type=finite("--duration"), default=10.0, help="walk after standing (s)")
    p.add_argument("--speed", type=finite("--speed"), default=0.8, help="commanded speed (m/s)")
    p.add_argument("--drop", type=finite("--drop"), default=0.0, help="probability of losing a state packet")
    p.add_argument("--latency-ms", type=finite("--latency-ms"), default=0.0, help="state packet delay")
    p.add_argument("--seed", type=int, default=0, help="the emulator's seed")
    p.add_argument(
        "--watchdog-ms",
        type=positive_float("--watchdog-ms"),
        default=None,
        help="the client's watchdog (default: the real robot's 50 ms)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    add_profile_option(p)
    p.set_defaults(run=_run_udp)


def _run_udp(args) -> int:
    from semloco.bench.udp_link import format_udp, run_udp_bench
    from semloco.sim.udp_emulator import Faults

    faults = Faults(latency_s=args.latency_ms / 1e3, drop=args.drop)
    watchdog_s = None if args.watchdog_ms is None else args.watchdog_ms / 1e3
    report = run_udp_bench(
        args.duration, args.speed, faults, seed=args.seed, profile=args.profile, watchdog_s=watchdog_s
    )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_json(args.out, report)
    print(json.dumps(report) if args.json else format_udp(report))
    return 0 if report["error"] is None else 1


def add_trail(bench) -> None:
    """Add ``semloco bench trail``."""
    p = bench.add_parser("trail", help="skill policies on a trail: time, failures, speed per terrain, energy")
    p.add_argument(
        "--policies",
        default="fixed-slow,fixed-fast,oracle",
        help="comma-separated: fixed-slow|fixed-mean|fixed-medium|fixed-fast|fixed:SPEED|oracle|"
        "demonstrator|learned:CKPT|speed-only:CKPT|gait-only:CKPT",
    )
    p.add_argument(
        "--trail", default="paper_test_trail", help="trail name, terrain name (its course) or TOML"
    )
    _add_run_options(p, 1, "seeds per policy", "runs/trail", "report folder (runs/ inside: resume)")
    p.add_argument("--max-failures", type=positive_int("--max-failures"), default=50)
    cli_args.add_controller_option(p)
    p.set_defaults(run=_run_trail)


def _add_run_options(p, repeats: int, repeats_help: str, out: str, out_help: str) -> None:
    """The options every trail-walking benchmark shares: seeds, workers or Ray, the report
    folder, JSON output, the robot profile and the camera's looks."""
    p.add_argument("--repeats", type=positive_int("--repeats"), default=repeats, help=repeats_help)
    p.add_argument("--workers", type=positive_int("--workers"), default=1, help="local processes")
    p.add_argument("--out", type=Path, default=Path(out), help=out_help)
    p.add_argument(
        "--ray",
        nargs="?",
        const="auto",
        default=None,
        metavar="ADDRESS",
        help="run on a Ray cluster (default address: auto; 'local' starts one here)",
    )
    p.add_argument("--json", action="store_true")
    add_profile_option(p)
    add_looks_option(p)
    p.add_argument(
        "--steering",
        choices=("operator", "odometry"),
        default="operator",
        help="who steers: 'operator' (as in the paper, a person: the same law on the true pose for "
        "every policy) or 'odometry' (each policy's own yaw rate from its drifting odometry)",
    )


def _run_trail(args) -> int:
    from semloco.bench.trail import progress_line, run_trail_bench
    from semloco.bench.trail_report import format_trail

    policies = policy_list(args.policies)
    report = run_trail_bench(
        policies,
        args.trail,
        args.repeats,
        args.workers,
        args.out,
        None if args.json else progress_line,
        args.max_failures,
        ray_address=args.ray,
        profile=args.profile,
        steering=args.steering,
        controller_config=cli_args.controller_from_toml(args.controller),
        inline=False,  # every run in a fresh process, as `semloco.bench.procs` makes it
        looks=args.looks,
    )
    print(
        json.dumps(report.to_json()) if args.json else format_trail(report) + f"\nreport: {args.out}/trail.md"
    )
    return 0


def add_unseen(bench) -> None:
    """Add ``semloco bench unseen``."""
    from semloco.bench.unseen import UNSEEN_TRAILS

    p = bench.add_parser(
        "unseen", help="the paper's unseen trails (Table 3): mean speed per trail beside the paper's"
    )
    p.add_argument(
        "--policies", required=True, help="comma-separated, as for `bench trail` (e.g. learned:CKPT)"
    )
    p.add_argument("--trails", nargs="+", default=list(UNSEEN_TRAILS), help="trail names or TOML paths")
    _add_run_options(
        p, 3, "seeds per trail and policy", "runs/unseen", "report folder (one trail folder inside: resume)"
    )
    p.set_defaults(run=_run_unseen)


def _run_unseen(args) -> int:
    from semloco.bench.trail import progress_line
    from semloco.bench.unseen import format_unseen, run_unseen_bench

    policies = policy_list(args.policies)
    report = run_unseen_bench(
        policies,
        args.trails,
        args.repeats,
        args.workers,
        args.out,
        None if args.json else progress_line,
        ray_address=args.ray,
        profile=args.profile,
        steering=args.steering,
        inline=False,  # every run in a fresh process, as `semloco.bench.procs` makes it
        looks=args.looks,
    )
    print(
        json.dumps(report.to_json())
        if args.json
        else format_unseen(report) + f"\nreport: {args.out}/unseen.md"
    )
    return 0
