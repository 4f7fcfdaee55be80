"""Record demonstrations: walk trails in `A1TerrainEnv`, one frame + command per skill period."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from semloco.demos.dataset import DemoDataset, DemoWriter, Frame, chunk_paths
from semloco.demos.demonstrator import DemonstratorConfig, ScriptedDemonstrator, heading_of

DEMONSTRATORS = ("scripted", "teleop", "gamepad")


def _existing(root: Path) -> tuple[int, int]:
    """(frames, next walk id) already in a folder, for resuming."""
    if not chunk_paths(root):
        return 0, 0
    ds = DemoDataset(root)
    walks = [c.meta.get("walk_id", -1) for c in ds.chunks(images=False)]
    return len(ds), max(walks) + 1


def collect(
    out: Path | str,
    trails: list[str],
    frames: int,
    demonstrator: str = "scripted",
    seed: int = 0,
    image_size: tuple[int, int] = (424, 240),
    labels: bool = True,
    chunk_frames: int = 200,
    config: DemonstratorConfig | None = None,
    progress: bool = True,
    max_walk_frames: int | None = None,
) -> dict:
    """Walk ``trails`` in turn (each walk a new terrain seed) until ``out`` holds ``frames`` frames.

    An existing folder is resumed: its frames count toward ``frames`` and new walks continue its
    walk numbering. Each walk ends at the trail's end, on a failure, or after
    ``max_walk_frames``. Returns `dataset_info`-like counts of what this call recorded.
    """
    from semloco.envs.a1_terrain import LOOK_AHEAD_M, A1TerrainEnv
    from semloco.terrain import load_catalogue, load_trail

    if demonstrator not in DEMONSTRATORS:
        raise ValueError(f"demonstrator must be one of {DEMONSTRATORS}, got {demonstrator!r}")
    if frames < 1:
        raise ValueError(f"frames must be ≥ 1, got {frames}")
    if not trails:
        raise ValueError("give at least one trail")
    catalogue = load_catalogue()
    specs = [load_trail(t, catalogue) for t in trails]  # unknown trails fail here, before any work
    out = Path(out)
    cfg = config or DemonstratorConfig()
    writer = DemoWriter(
        out,
        image_size,
        chunk_frames,
        info={"frame_dt_s": 0.3325, "demonstrator": demonstrator, "config": asdict(cfg)},
    )
    have, walk_id = _existing(out)
    recorded, failures, walks = 0, 0, 0
    bar = _progress(total=frames, initial=min(have, frames), enabled=progress)
    try:
        while have + recorded < frames:
            spec = specs[walk_id % len(specs)]
            env = A1TerrainEnv(
                trail=spec,
                image_size=image_size,
                terrain_seed=seed * 100_003 + walk_id,
                segmentation=labels,
            )
            try:
                obs, info = env.reset(seed=seed * 7919 + walk_id)
                if demonstrator == "scripted":
                    policy = ScriptedDemonstrator(
                        lambda x, env=env: env.world.terrain_at(x).max_safe_speed_mps,
                        env.timing.skill_dt_s,
                        cfg,
                        look_ahead_m=LOOK_AHEAD_M,
                        seed=seed * 31 + walk_id,
                    )
                else:
                    from semloco.demos.teleop import GamepadTeleop, KeyboardTeleop

                    policy = (KeyboardTeleop if demonstrator == "teleop" else GamepadTeleop)(env)
                writer.begin(
                    {
                        "trail": spec.name,
                        "walk_id": walk_id,
                        "terrain_seed": seed * 100_003 + walk_id,
                        "reset_seed": seed * 7919 + walk_id,
                        "demonstrator": demonstrator,
                    }
                )
                n = 0
                while have + recorded < frames and (max_walk_frames is None or n < max_walk_frames):
                    speed, yaw = policy(info["x_m"], info["y_m"], heading_of(obs["proprio"]))
                    if getattr(policy, "done", False):
                        break
                    x_look = info["x_m"] + LOOK_AHEAD_M
                    writer.append(
                        Frame(
                            image=obs["image"],
                            labels=info.get("labels"),
                            speed_cmd_mps=speed,
                            yaw_cmd_rps=yaw,
                            proprio=obs["proprio"],
                            time_s=info["time_s"],
                            x_m=info["x_m"],
                            y_m=info["y_m"],
                            terrain=info["terrain"],
                            terrain_ahead=info["terrain_ahead"],
                            max_safe_speed_ahead_mps=info["max_safe_speed_ahead_mps"],
                            segment=int(spec.segment_index(min(x_look, spec.length_m - 1e-6))),
                        )
                    )
                    n += 1
                    recorded += 1
                    bar.update(1)
                    obs, _, terminated, truncated, info = env.step(np.array([speed, yaw], np.float32))
                    if terminated:
                        failures += 1
                    if terminated or truncated:
                        break
                writer.flush()
                walks += 1
                walk_id += 1
                if getattr(policy, "done", False):
                    break
            finally:
                if hasattr(policy, "close"):
                    policy.close()
                env.close()
    finally:
        writer.close()  # an interrupt keeps every frame recorded so far
        bar.close()
    return {
        "out": str(out),
        "recorded": recorded,
        "frames": have + recorded,
        "walks": walks,
        "failures": failures,
    }


def _progress(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="frame", desc="collect", disable=not enabled)


def summary_json(result: dict) -> str:
    return json.dumps(result, indent=2)
