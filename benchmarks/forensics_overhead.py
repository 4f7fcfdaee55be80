"""What fall forensics cost an env step: the same walk with the tick recorder on and off.

Run it from the repository with the project's venv python::

    python benchmarks/forensics_overhead.py [--trail paper_test_trail] [--speed 0.8]
        [--steps 200] [--block 10] [--cameras off on] [--out docs/results/forensics_overhead.json]

For each camera setting, one env of the trail walks ahead in blocks of ``--block`` steps,
its backend's `semloco.sim.recorder.TickRecorder` switched on and off from block to block
(``backend.recorder = None`` is forensics off), the order swapped every round (on off, off on,
...): one env, so nothing but the recorder differs between the two (two envs side by side with
the same settings differed by 3 % in one check here), and
neighbouring blocks share the shared machine's load. Every step's wall time
(``time.perf_counter``) and CPU time (``time.process_time``) is kept, ``--steps`` of each. A
failure or the trail's end is reset untimed. The report gives, per camera setting, the median
and total step times with the recorder on and off and the ratios on / off of the medians, of
the totals and, round by round, of the two neighbouring blocks' totals (``ratio_paired_*``:
their median and quartiles), and the recorder's own tick cost timed in a tight loop on the
live env (``recorder_tick_us``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from semloco.envs import make_terrain_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import checkout_sha, machine_info, write_report

ROOT = Path(__file__).resolve().parents[1]
WARMUP_STEPS = 3
TICK_LOOP_CALLS = 20_000


class TimedWalk:
    """One env walking ``speed_mps`` straight ahead, its steps timed (wall and CPU) into the
    lists of the recorder's state: ``times[True]`` with forensics on, ``times[False]`` off."""

    def __init__(self, trail: str, speed_mps: float, camera: bool):
        self.env = make_terrain_env(trail=trail, camera=camera)
        self.recorder = self.env.backend.recorder
        self.action = np.array([speed_mps, 0.0], np.float32)
        self.times: dict[bool, tuple[list[float], list[float]]] = {True: ([], []), False: ([], [])}
        self.resets = 0
        self.env.reset(seed=0)
        for _ in range(WARMUP_STEPS):
            self._step()

    def _step(self) -> tuple[float, float]:
        w0, c0 = time.perf_counter(), time.process_time()
        *_, terminated, truncated, _ = self.env.step(self.action)
        dt = (time.perf_counter() - w0, time.process_time() - c0)
        if terminated or truncated:  # walk on from a fresh start, untimed
            self.resets += 1
            self.env.reset(seed=self.resets)
        return dt

    def steps(self, n: int, forensics: bool) -> tuple[float, float]:
        """Walk ``n`` timed steps with the recorder on or off; their total wall and CPU time."""
        self.env.backend.recorder = self.recorder if forensics else None
        wall_s, cpu_s = self.times[forensics]
        for _ in range(n):
            wall, cpu = self._step()
            wall_s.append(wall)
            cpu_s.append(cpu)
        self.env.backend.recorder = self.recorder
        return sum(wall_s[-n:]), sum(cpu_s[-n:])

    def close(self) -> None:
        self.env.close()


def recorder_tick_us(env) -> float:
    """The recorder's `tick` on ``env``'s live state and controller, µs a call (tight loop)."""
    backend = env.backend
    recorder, controller = backend.recorder, env.controller
    state = backend.robot.read_state()
    skill = env.selector.skill(1.0)
    recorder.tick(0.0, state, controller, skill)  # compiled before timing
    t0 = time.perf_counter()
    for k in range(TICK_LOOP_CALLS):
        recorder.tick(k * 0.0025, state, controller, skill)
    return 1e6 * (time.perf_counter() - t0) / TICK_LOOP_CALLS


def _summary(wall_s: list[float], cpu_s: list[float]) -> dict:
    wall, cpu = np.array(wall_s), np.array(cpu_s)
    return {
        "steps": len(wall),
        "median_wall_ms": round(1e3 * float(np.median(wall)), 3),
        "median_cpu_ms": round(1e3 * float(np.median(cpu)), 3),
        "total_wall_s": round(float(wall.sum()), 3),
        "total_cpu_s": round(float(cpu.sum()), 3),
    }


def _quartiles(ratios: list[float]) -> dict:
    """Median and quartiles of the rounds' paired ratios."""
    q1, q2, q3 = np.percentile(ratios, [25, 50, 75])
    return {"median": round(float(q2), 4), "q1": round(float(q1), 4), "q3": round(float(q3), 4)}


def measure(trail: str, speed_mps: float, camera: bool, steps: int, block: int) -> dict:
    """The on/off comparison for one camera setting (see the module docstring)."""
    walk = TimedWalk(trail, speed_mps, camera)
    paired: dict[str, list[float]] = {"wall": [], "cpu": []}
    try:
        for k in range(-(-steps // block)):
            n = min(block, steps - k * block)
            blocks = {on: walk.steps(n, on) for on in ((True, False) if k % 2 == 0 else (False, True))}
            # the round's two blocks, on / off: neighbours in time share the machine's load
            paired["wall"].append(blocks[True][0] / blocks[False][0])
            paired["cpu"].append(blocks[True][1] / blocks[False][1])
        tick_us = recorder_tick_us(walk.env)
        ticks_per_step = walk.env.timing.ticks_per_skill
    finally:
        walk.close()
    a, b = _summary(*walk.times[True]), _summary(*walk.times[False])
    return {
        "camera": camera,
        "on": a,
        "off": b,
        "resets": walk.resets,
        "ratio_median_wall": round(a["median_wall_ms"] / b["median_wall_ms"], 4),
        "ratio_median_cpu": round(a["median_cpu_ms"] / b["median_cpu_ms"], 4),
        "ratio_total_wall": round(a["total_wall_s"] / b["total_wall_s"], 4),
        "ratio_total_cpu": round(a["total_cpu_s"] / b["total_cpu_s"], 4),
        "ratio_paired_wall": _quartiles(paired["wall"]),
        "ratio_paired_cpu": _quartiles(paired["cpu"]),
        "recorder_tick_us": round(tick_us, 3),
        "ticks_per_step": ticks_per_step,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trail", default="paper_test_trail")
    parser.add_argument("--speed", type=float, default=0.8, help="commanded speed (m/s)")
    parser.add_argument("--steps", type=int, default=200, help="timed steps per env and camera setting")
    parser.add_argument("--block", type=int, default=10, help="steps of one env before the other's")
    parser.add_argument("--cameras", nargs="+", choices=("off", "on"), default=["off", "on"])
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "forensics_overhead.json")
    args = parser.parse_args()
    rows = []
    for setting in args.cameras:
        row = measure(args.trail, args.speed, setting == "on", args.steps, args.block)
        rows.append(row)
        print(
            f"camera {setting}: on/off median wall {row['ratio_median_wall']}, "
            f"cpu {row['ratio_median_cpu']}; "
            f"total wall {row['ratio_total_wall']}, cpu {row['ratio_total_cpu']}; "
            f"paired cpu {row['ratio_paired_cpu']['median']}; "
            f"recorder tick {row['recorder_tick_us']} µs",
            flush=True,
        )
    write_report(
        args.out,
        {
            "command": ["python", "benchmarks/forensics_overhead.py", *sys.argv[1:]],
            "checkout": checkout_sha(ROOT),
            "trail": args.trail,
            "speed_mps": args.speed,
            "steps": args.steps,
            "block": args.block,
            "machine": machine_info(),
            "settings": rows,
        },
    )


if __name__ == "__main__":
    main()
