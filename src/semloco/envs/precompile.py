"""Compile the numba kernels into their on-disk cache before the first walk.

Every compiled kernel (`semloco.jit`) is compiled to machine code at its first call and cached
beside its source, so the first walk of a fresh install spends most of a minute compiling
and every later process loads the cache. `precompile` does that compiling up front, in two
parts that share few kernels and so run side by side in two processes:

- ``controller``: the locomotion controller (stance QP, gait, swing, estimators) walking a
  few ticks on synthetic sensor readings, no simulator;
- ``world``: the realistic A1 on a deep-grass trail (actuator, sensing, the feet's plates,
  the stems' drag, the failure recorder, odometry), stepped by motor commands.

`semloco precompile` runs it; ``make setup`` and the test suite's warm-up call it.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

WARM_TICKS = 40
"""Controller ticks of the ``controller`` part: past the first stance and swing of each leg
pair at the trot's stepping frequency, so every branch that compiles on first use is taken."""


def compile_controller() -> None:
    """Walk the controller `WARM_TICKS` ticks on readings of a standing A1 (no simulator)."""
    from semloco.control import GaitSelector, LocomotionController
    from semloco.robot import a1
    from semloco.robot.types import RobotState

    controller = LocomotionController()
    state = RobotState(
        q=a1.STAND_POSE_RAD.copy(),
        foot_force_n=np.full(a1.NUM_LEGS, 30.0),
    )
    controller.reset(state, standing=True)
    skill = GaitSelector().skill(1.0, 0.0)
    for k in range(WARM_TICKS):
        controller.step(replace(state, t_s=k * a1.CONTROL_DT_S), skill)


def compile_world() -> None:
    """Step the realistic A1 on a deep-grass trail by motor commands (one env step)."""
    from semloco.envs import make_terrain_env
    from semloco.robot import a1

    env = make_terrain_env(trail="deep_grass", camera=False, action_mode="motor")
    try:
        env.reset(seed=0)
        action = {name: np.zeros(space.shape, space.dtype) for name, space in env.action_space.items()}
        action["q_des"][:] = a1.STAND_POSE_RAD  # hold the standing pose
        action["kp"][:], action["kd"][:] = 60.0, 2.0
        env.step(action)
    finally:
        env.close()


PARTS: dict[str, Callable[[], None]] = {"controller": compile_controller, "world": compile_world}
"""The parts of `precompile`, by name."""


def precompile(workers: int = 2) -> float:
    """Compile every part of `PARTS` into the kernels' cache; returns the wall time (s).

    Parameters
    ----------
    workers : processes to compile in (1: one after another in this process; 2: each part in
        a fresh process of its own, side by side).
    """
    if workers < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers}")
    started = time.perf_counter()
    if workers == 1:
        for part in PARTS.values():
            part()
    else:
        with ProcessPoolExecutor(min(workers, len(PARTS)), mp_context=mp.get_context("spawn")) as pool:
            for future in [pool.submit(part) for part in PARTS.values()]:
                future.result()
    return time.perf_counter() - started
