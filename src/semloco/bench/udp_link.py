"""The UDP link's real-time figures: the controller walking an emulated A1 over loopback.

``semloco bench udp`` starts `semloco.sim.udp_emulator.A1Emulator` in a process of its own (it
keeps its 400 Hz clock there, as the robot does), walks the controller against it through
`semloco.sim.udp_walk.run_udp_walk`, and reports the control loop's rate and period jitter, the
periods that overran, states per command, the controller's tick time, and both ends' packet
counts. These are wall-clock figures of this machine at this moment, so they are measured here
and not asserted by tests (which check the link's counts, order and contents).
"""

from __future__ import annotations

import multiprocessing
import os
import platform
from dataclasses import asdict, replace

from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.sim.udp_emulator import A1Emulator, Faults
from semloco.sim.udp_walk import UdpWalkConfig, run_udp_walk

LOOPBACK = "127.0.0.1"
# the emulator serves this long past the walk, so that it outlives the client's last packets
_EMULATOR_MARGIN_S = 2.0


def _serve(conn, faults: Faults, duration_s: float, seed: int, profile: str) -> None:
    emulator = A1Emulator(0, host=LOOPBACK, faults=faults, seed=seed, profile=profile)
    try:
        conn.send(emulator.address[1])
        emulator.serve(duration_s, stop=conn.poll)  # the bench says when its walk is over
    finally:
        emulator.close()
        conn.send({"received": emulator.received, "rejected": emulator.rejected, "sent": emulator.sent})
        conn.close()


def run_udp_bench(
    duration_s: float = 10.0,
    speed_mps: float = 0.8,
    faults: Faults | None = None,
    seed: int = 0,
    profile: str = DEFAULT_PROFILE,
    watchdog_s: float | None = None,
) -> dict:
    """Walk ``duration_s`` at ``speed_mps`` against an emulated A1 on loopback UDP.

    Parameters
    ----------
    duration_s : the walk after standing up and settling (s).
    speed_mps : commanded forward speed (m/s).
    faults : faults the emulator injects on its state packets (default: none).
    seed : the emulator's seed (its faults and its robot's sensing noise).
    profile : the emulated A1 (`semloco.robot.profiles`).
    watchdog_s : the client's watchdog (None: the real robot's 50 ms).

    Returns
    -------
    dict
        The walk's result (`run_udp_walk`: ``mean_speed_mps``, ``falls``, ``error``,
        ``tick_ms_median``, ``tick_ms_p99``, ``link`` with ``loop_hz``,
        ``period_jitter_ms_p99``, ``late_periods``, ``states_per_command`` and the client's
        counters), ``emulator`` (its ``received``, ``rejected``, ``sent``), and what was run
        (``duration_s``, ``speed_mps``, ``faults``, ``seed``, ``profile``, ``machine``).
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s must be positive, got {duration_s}")
    robot_profile(profile)  # an unknown profile fails before anything starts
    faults = faults or Faults()
    walk = UdpWalkConfig(
        f"udp://{LOOPBACK}:0", speed_mps=speed_mps, duration_s=duration_s, watchdog_s=watchdog_s
    )
    serve_s = walk.stand_up_s + walk.settle_s + duration_s + _EMULATOR_MARGIN_S
    ours, theirs = multiprocessing.get_context("spawn").Pipe()
    emulator = multiprocessing.get_context("spawn").Process(
        target=_serve, args=(theirs, faults, serve_s, seed, profile), daemon=True
    )
    emulator.start()
    try:
        if not ours.poll(120.0):
            raise RuntimeError("the emulator did not start within 120 s")
        port = ours.recv()
        result = run_udp_walk(replace(walk, url=f"udp://{LOOPBACK}:{port}"))
        ours.send("stop")
        counts = ours.recv() if ours.poll(serve_s + 30.0) else None
    finally:
        emulator.join(timeout=serve_s + 30.0)
        if emulator.is_alive():
            emulator.terminate()
            emulator.join()
    return {
        "duration_s": duration_s,
        "speed_mps": speed_mps,
        "faults": asdict(faults),
        "seed": seed,
        "profile": profile,
        "machine": {
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
            "processor": platform.processor() or platform.machine(),
        },
        **result,
        "emulator": counts,
    }


def format_udp(r: dict) -> str:
    """One paragraph: the loop rate and jitter, overruns, states per command, the walk."""
    link = r["link"]
    rate = (
        f"loop {link['loop_hz']:.0f} Hz, period jitter p99 {link['period_jitter_ms_p99']:.2f} ms"
        if link["loop_hz"] is not None
        else "no loop rate (too few periods)"
    )
    tick = f"{r['tick_ms_median']:.2f} ms" if r["tick_ms_median"] is not None else "-"
    speed = f"{r['mean_speed_mps']:.3f}" if r["mean_speed_mps"] is not None else "-"
    stopped = "" if r["error"] is None else f"; stopped: {r['error']}"
    return (
        f"{rate}, {link['late_periods']} late periods, {link['states_per_command']:.3f} states per "
        f"command ({link['sent']} sent, {link['received']} received, {link['stale']} stale); tick "
        f"median {tick}; walked {speed} m/s for {r['speed_mps']} commanded, {r['falls']} falls{stopped}"
    )
