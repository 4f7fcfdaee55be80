"""Compile the numba kernels into their on-disk cache before the first walk.

Every compiled kernel (`semloco.jit`) is compiled to machine code at its first call and cached
beside its source, so the first walk of a fresh install spends most of a minute compiling
and every later process loads the cache. `precompile` does that compiling up front: one env
step of the realistic A1 on a deep-grass trail (controller, actuator, sensing, the feet's
plates, the stems' drag, the failure recorder, odometry) and one on a field with its feet on
plates (the field's height and placement kernels).

`semloco precompile` runs it; ``make setup`` and the test suite's warm-up call it.
"""

from __future__ import annotations

import time

import numpy as np

WARM_FIELD = {
    "size_m": [4.0, 4.0],
    "cell_m": 2.0,
    "default": "grass",
    "start": [1.0, 2.0],
    "goal": [3.0, 2.0],
}
"""The field of the field step: small, one class with bumps."""


def precompile() -> float:
    """Step the A1 once on a deep-grass trail and once on a small field, so that every kernel
    a walk calls is compiled and cached; returns the wall time (s)."""
    from semloco.envs import make_field_env, make_terrain_env
    from semloco.terrain.field import field_from_mapping
    from semloco.terrain.layouts import FieldWorldConfig

    started = time.perf_counter()
    walk = np.array([1.0, 0.0], np.float32)
    envs = (
        lambda: make_terrain_env(trail="deep_grass", camera=False),
        lambda: make_field_env(
            field=field_from_mapping("warm", WARM_FIELD),
            camera=False,
            field_world=FieldWorldConfig(foot_contact="surface"),
        ),
    )
    for make in envs:
        env = make()
        try:
            env.reset(seed=0)
            env.step(walk)
        finally:
            env.close()
    return time.perf_counter() - started
