"""``semloco bench env``: what the Gymnasium env costs (`semloco.bench.env_perf`), under one
range of looks or several side by side."""

from __future__ import annotations

import json
from pathlib import Path

from semloco.cli.args import add_profile_option, looks_list, positive_int


def add_env(bench) -> None:
    """Add ``semloco bench env``."""
    ep = bench.add_parser("env", help="env cost: skill-level step (control + camera), reset, build")
    ep.add_argument("--trail", default="paper_test_trail")
    ep.add_argument("--steps", type=positive_int("--steps"), default=30, help="skill steps to time")
    ep.add_argument("--resets", type=positive_int("--resets"), default=3, help="resets to time")
    ep.add_argument(
        "--no-camera",
        dest="camera",
        action="store_false",
        help="do not render the front camera: time the physics and control alone",
    )
    ep.add_argument(
        "--looks",
        type=looks_list,
        default=("plain",),
        metavar="RANGES",
        help="the camera's range of looks (plain, train, heldout); several, comma-separated, time "
        "their envs side by side (interleaved steps) and give each one's ratio to the first",
    )
    ep.add_argument(
        "--appearance", type=Path, default=None, metavar="TOML",
        help="another appearance file for the ranges of looks (default: envs/appearance.toml)",
    )  # fmt: skip
    ep.add_argument("--json", action="store_true")
    add_profile_option(ep)
    ep.set_defaults(run=_run_env_perf)


def _run_env_perf(args) -> int:
    from semloco.bench.env_perf import run_env_perf, run_looks_cost

    if len(args.looks) > 1:
        if not args.camera:
            raise SystemExit("--looks with several ranges times the camera: drop --no-camera")
        r = run_looks_cost(
            args.looks, args.trail, args.steps, profile=args.profile, appearance_path=args.appearance
        )
        if args.json:
            print(json.dumps(r))
        else:
            for name, row in r["looks"].items():
                print(
                    f"{name}: step median {row['step_ms_median']:.1f} ms, {row['ratio']:.3f}x {args.looks[0]}"
                )
        return 0
    r = run_env_perf(
        args.trail,
        args.steps,
        resets=args.resets,
        camera=args.camera,
        profile=args.profile,
        looks=args.looks[0],
    )
    if args.json:
        print(json.dumps(r))
    else:
        camera = "" if r["camera"] else ", no camera"
        print(
            f"{r['trail']} ({r['trail_length_m']:.0f} m{camera}): step median {r['step_ms_median']:.1f} ms "
            f"(p90 {r['step_ms_p90']:.1f}), {r['realtime_factor']:.2f}x real time; reset max "
            f"{r['reset_s_max']:.3f} s; build {r['build_s']:.2f} s"
        )
    return 0
