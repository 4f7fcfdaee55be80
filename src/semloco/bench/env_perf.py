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
    looks: str = "plain",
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
    profile : the simulated robot.
    looks : the camera's range of looks (`semloco.envs.looks`).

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
    env = make_terrain_env(trail=trail, camera=camera, profile=profile, looks=looks)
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
        "looks": looks,
    }


def run_looks_cost(
    looks: tuple[str, ...] = ("plain", "train", "heldout"),
    trail: str = "paper_test_trail",
    steps: int = 30,
    speed_mps: float = 1.0,
    profile: str = DEFAULT_PROFILE,
    appearance_path=None,
) -> dict:
    """The camera env's step under each range of looks, timed side by side: one env per
    range, their steps interleaved (a step of each in turn), so a shared machine's load falls
    on all alike; the medians and their ratios to the first range's. ``appearance_path``:
    another appearance file (None: the shipped one).

    Returns
    -------
    dict
        ``step_ms_median`` and ``ratio`` per range (``ratio`` to ``looks[0]``), with the
        settings.
    """
    from semloco.envs import make_terrain_env

    if steps < 1 or len(looks) < 2:
        raise ValueError(f"timing looks side by side needs steps ≥ 1 and two ranges, got {steps}, {looks}")
    envs = {
        name: make_terrain_env(trail=trail, profile=profile, looks=name, appearance_path=appearance_path)
        for name in looks
    }
    times: dict[str, list[float]] = {name: [] for name in looks}
    action = np.array([speed_mps, 0.0], np.float32)
    try:
        for env in envs.values():
            env.reset(seed=0)
            env.step(action)  # the first frame uploads every texture: not a step's cost
        for _ in range(steps):
            for name, env in envs.items():
                t0 = time.perf_counter()
                _, _, terminated, truncated, _ = env.step(action)
                times[name].append(time.perf_counter() - t0)
                if terminated or truncated:
                    env.reset(seed=0)
    finally:
        for env in envs.values():
            env.close()
    medians = {name: 1e3 * float(np.median(t)) for name, t in times.items()}
    base = medians[looks[0]]
    return {
        "trail": trail,
        "steps": steps,
        "speed_mps": speed_mps,
        "profile": profile,
        "camera": True,
        "appearance": str(appearance_path) if appearance_path is not None else "envs/appearance.toml",
        "looks": {name: {"step_ms_median": medians[name], "ratio": medians[name] / base} for name in looks},
    }
