"""Where a skill period of the trail env goes: each part of `SemlocoEnv.step` timed, in ms.

Run it from the repository with the project's venv python::

    python benchmarks/env_step_profile.py [--steps 200] [--trail paper_test_trail] [--no-camera]
                                          [--clock cpu|wall] [--out build/env-step-profile.json]

The env is ``gym.make("semloco/A1Terrain-v0", trail=...)`` walked at 1 m/s straight ahead.
Each part is timed by wrapping the function that does it (a wrapper costs about a
microsecond a call, so the per-tick parts read a little high): the ticks' controller step,
physics (`MujocoRobot.apply`), odometry and fall checks; the front camera's culling test,
height-field uploads, scene update (``mjv_updateScene``), draw (``mjr_render``) and readback
(``mjr_readPixels``, with the flip); and the step's tail (proprioception, observation, info).
The state read (`MujocoRobot.read_state`) is counted in the ticks and in the tail alike.
``other`` is the rest of the step. Medians are over the steps, parts summed within a step.
``--clock cpu`` (the default) times in CPU seconds of the process (``time.process_time``: Mesa's
rasteriser threads included, and nothing that other programs on a shared machine take).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

import gymnasium as gym
import numpy as np

import semloco  # noqa: F401  (registers the env ids, picks the GL back end)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import machine_info, write_report

_SPENT: dict[str, float] = defaultdict(float)
_CLOCK = {"cpu": time.process_time, "wall": time.perf_counter}
clock = time.process_time


def _timed(owner, name: str, part: str) -> None:
    """Replace ``owner.name`` by a wrapper adding its wall time to ``_SPENT[part]``."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t0 = clock()
        try:
            return inner(*args, **kwargs)
        finally:
            _SPENT[part] += clock() - t0

    setattr(owner, name, wrapper)


def instrument(env) -> None:
    """Wrap the parts of ``env``'s step (instance attributes and the mujoco functions)."""
    import mujoco

    from semloco.envs import backends

    backend, robot = env.backend, env.robot
    _timed(env.controller, "step", "tick: controller")
    _timed(robot, "apply", "tick: physics")
    _timed(env.odometry, "advance", "tick: odometry")
    _timed(backend.world, "update", "tick: world update")
    _timed(robot, "read_state", "tick: read state")
    _timed(robot, "privileged_state", "tick: fall check, truth")
    _timed(backend._slips, "sample", "tick: fall check, slips")
    _timed(backends, "fall_reason", "tick: fall check, reason")
    _timed(backend, "_ticks", "ticks (all)")
    _timed(env, "_measure", "tail: measure (with frame)")
    _timed(env, "_observation", "tail: observation")
    _timed(env, "_info", "tail: info")
    _timed(env, "_judge", "tail: judge")
    for name, part in (
        ("mjv_updateScene", "frame: scene update"),
        ("mjr_render", "frame: draw"),
        ("mjr_readPixels", "frame: readback"),
        ("mjr_uploadHField", "frame: hfield upload"),
    ):
        _timed(mujoco, name, part)
    if env._camera_on:
        cam = backend.camera  # built now, so that its parts can be wrapped
        _timed(cam, "outside_view", "frame: culling test")
        _timed(backend, "frame", "frame (all)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--trail", default="paper_test_trail")
    parser.add_argument("--no-camera", action="store_true")
    parser.add_argument("--clock", choices=sorted(_CLOCK), default="cpu")
    parser.add_argument("--out", type=Path, default=Path("build/env-step-profile.json"))
    args = parser.parse_args()
    global clock
    clock = _CLOCK[args.clock]

    env = gym.make("semloco/A1Terrain-v0", trail=args.trail, camera=not args.no_camera).unwrapped
    instrument(env)
    action = np.array([1.0, 0.0], np.float32)
    parts: dict[str, list[float]] = defaultdict(list)
    try:
        env.reset(seed=0)
        for k in range(args.steps + 3):
            _SPENT.clear()
            t0 = clock()
            *_, terminated, truncated, _ = env.step(action)
            total = clock() - t0
            if k >= 3:  # warm-up: the first frames upload every texture and tile
                parts["step"].append(total)
                for part, spent in _SPENT.items():
                    parts[part].append(spent)
            if terminated or truncated:
                env.reset()
    finally:
        env.close()
    steps = len(parts["step"])
    median_ms = {p: 1e3 * float(np.median(v + [0.0] * (steps - len(v)))) for p, v in sorted(parts.items())}
    mean_ms = {p: 1e3 * float(np.sum(v)) / steps for p, v in sorted(parts.items())}
    for part in median_ms:
        print(f"{part:30s} median {median_ms[part]:7.2f} ms   mean {mean_ms[part]:7.2f} ms")
    report = {
        "command": ["python", *sys.argv],
        "trail": args.trail,
        "camera": not args.no_camera,
        "clock": args.clock,
        "steps": steps,
        "machine": machine_info(),
        "median_ms": median_ms,
        "mean_ms": mean_ms,
    }
    write_report(args.out, report)


if __name__ == "__main__":
    main()
