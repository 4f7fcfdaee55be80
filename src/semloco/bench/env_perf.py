"""``semloco bench env``: cost of the Gymnasium env on a long trail (step, reset, build)."""

from __future__ import annotations

import time

import numpy as np

from semloco.robot.profiles import DEFAULT_PROFILE


def run_env_perf(
    trail: str = "paper_test_trail",
    steps: int = 30,
    speed_mps: float = 1.0,
    resets: int = 3,
    camera: bool = True,
    profile: str = DEFAULT_PROFILE,
) -> dict:
    """Build the env, time ``resets`` resets (at different places along the trail) and
    ``steps`` skill-level steps (1/3 s of control plus one 424×240 camera frame each).

    Parameters
    ----------
    trail : trail name, terrain name (its course) or TOML path.
    steps : skill-level steps to time (≥ 1).
    speed_mps : the commanded forward speed of every step.
    resets : resets to time (≥ 1), spread along the trail.
    camera : render the front camera; False times the physics and control alone.

    Returns
    -------
    dict
        JSON-ready figures under the keys documented in ``docs/benchmarks.md``
        (``step_ms_median``, ``reset_s_median``, ...), with ``camera`` saying which was timed.
    """
    from semloco.envs import make_terrain_env

    if steps < 1 or resets < 1:
        raise ValueError(f"bench env needs steps ≥ 1 and resets ≥ 1, got steps={steps}, resets={resets}")
    t0 = time.perf_counter()
    env = make_terrain_env(trail=trail, camera=camera, profile=profile)
    build_s = time.perf_counter() - t0
    try:
        reset_s = []
        length = env.task.trail.length_m
        for k in range(resets):
            t0 = time.perf_counter()
            env.reset(seed=k, options={"x_m": float(1.5 + k * (length - 10.0) / max(resets, 1))})
            reset_s.append(time.perf_counter() - t0)
        env.reset(seed=0)
        step_s = []
        action = np.array([speed_mps, 0.0], np.float32)
        for _ in range(steps):
            t0 = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(action)
            step_s.append(time.perf_counter() - t0)
            if terminated or truncated:
                env.reset()
        skill_dt = env.timing.skill_dt_s
    finally:
        env.close()
    median = float(np.median(step_s))
    return {
        "trail": trail,
        "trail_length_m": length,
        "build_s": build_s,
        "reset_s_max": float(max(reset_s)),
        "reset_s_median": float(np.median(reset_s)),
        "step_ms_median": 1e3 * median,
        "step_ms_p90": 1e3 * float(np.percentile(step_s, 90)),
        "skill_dt_s": skill_dt,
        "realtime_factor": skill_dt / median,
        "steps": steps,
        "resets": resets,
        "camera": bool(camera),
        "profile": profile,
    }
