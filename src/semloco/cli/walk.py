"""``semloco walk`` and ``semloco emulate``: the A1 walking under the MPC controller, and a UDP A1.

semloco walk [--speed M/S] [--yaw-rate RAD/S] [--duration S] [--push-n N --push-at S]
             [--payload-kg KG] [--slope-deg DEG] [--friction MU] [--model PATH]
             [--seed K] [--json] [--controller TOML] [--robot udp://HOST:PORT]
semloco emulate --port N [--host H] [--trail NAME] [--latency-ms MS] [--drop P] [--duplicate P]
                [--reorder P] [--corrupt P] [--duration S] [--seed K]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from semloco.cli.args import add_controller_option, add_profile_option, controller_from_toml, finite


def add_walk(sub) -> None:
    """Add ``semloco walk``."""
    p = sub.add_parser("walk", help="walk the simulated A1 headless under the MPC controller")
    p.add_argument("--speed", type=finite("--speed"), default=1.0, help="forward speed (m/s)")
    p.add_argument("--yaw-rate", type=finite("--yaw-rate"), default=0.0, help="turning rate (rad/s)")
    p.add_argument("--duration", type=finite("--duration"), default=10.0, help="walking time (s)")
    p.add_argument(
        "--push-n",
        type=finite("--push-n"),
        default=0.0,
        help="lateral push on the trunk (N, world +y) lasting 0.2 s",
    )
    p.add_argument("--push-at", type=finite("--push-at"), default=5.0, help="push start (s into the walk)")
    p.add_argument("--payload-kg", type=finite("--payload-kg"), default=0.0, help="mass added to the trunk")
    p.add_argument(
        "--slope-deg",
        type=finite("--slope-deg"),
        default=0.0,
        help="a ramp up then down of this angle, starting 1 m ahead",
    )
    p.add_argument("--friction", type=finite("--friction"), default=0.8, help="ground friction coefficient")
    p.add_argument("--model", type=Path, default=None, help="another A1 MJCF with the documented names")
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    add_controller_option(p)
    p.add_argument(
        "--robot",
        default=None,
        help="udp://HOST:PORT: walk a robot behind UDP (the A1, or `semloco emulate`)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_profile_option(p)
    p.set_defaults(run=_run_walk)


def _run_walk(args) -> int:
    if args.robot is not None:
        return _run_udp_walk(args)
    from semloco.control import ControllerConfig
    from semloco.robot import MujocoRobotConfig
    from semloco.sim.scene import WalkSceneSpec
    from semloco.sim.walk import WalkConfig, run_walk

    controller = controller_from_toml(args.controller) or ControllerConfig()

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
        robot=MujocoRobotConfig(profile=args.profile),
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


def add_emulate(sub) -> None:
    """Add ``semloco emulate``."""
    p = sub.add_parser("emulate", help="serve a MuJoCo A1 on UDP, speaking the A1's low-level protocol")
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--trail", default=None, help="put the robot on this trail (default: flat ground)")
    p.add_argument("--latency-ms", type=finite("--latency-ms"), default=0.0)
    p.add_argument("--drop", type=finite("--drop"), default=0.0, help="probability of losing a state packet")
    p.add_argument("--duplicate", type=finite("--duplicate"), default=0.0)
    p.add_argument("--reorder", type=finite("--reorder"), default=0.0)
    p.add_argument("--corrupt", type=finite("--corrupt"), default=0.0)
    p.add_argument("--duration", type=finite("--duration"), default=None, help="stop after this many seconds")
    p.add_argument("--seed", type=int, default=0)
    add_profile_option(p)
    p.set_defaults(run=_run_emulate)


def _run_emulate(args) -> int:
    import signal

    from semloco.sim.udp_emulator import A1Emulator, Faults

    # a plain `kill` ends the emulator like Ctrl-C does: through the finally below
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    faults = Faults(args.latency_ms / 1e3, args.drop, args.duplicate, args.reorder, args.corrupt)
    emu = A1Emulator(
        args.port, host=args.host, faults=faults, seed=args.seed, trail=args.trail, profile=args.profile
    )
    print(f"emulating an A1 on {emu.address[0]}:{emu.address[1]}", file=sys.stderr, flush=True)
    try:
        emu.serve(args.duration)
    finally:
        emu.close()
        print(f"received {emu.received}, rejected {emu.rejected}, sent {emu.sent}", file=sys.stderr)
    return 0


def add_precompile(sub) -> None:
    """Add ``semloco precompile``."""
    p = sub.add_parser(
        "precompile", help="compile the controller's and the simulator's kernels into their cache now"
    )
    p.set_defaults(run=_run_precompile)


def _run_precompile(args) -> int:
    from semloco.envs.precompile import precompile

    wall_s = precompile()
    print(f"semloco precompile: kernels compiled and cached in {wall_s:.1f} s", file=sys.stderr)
    return 0
