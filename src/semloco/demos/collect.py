"""Record demonstrations: walk trails in the trail env, one frame + command per skill period.

Walk ``w`` of seed ``s`` walks terrain seed ``s * 100 003 + w``, which must lie in the
demonstration range of `semloco.terrain.seeds` (a `ValueError` otherwise, before any walking:
the benchmarks judge policies on the evaluation range, which no demonstration may touch). The
scripted demonstrator is privileged: it reads the true ``x_m`` and ``y_m``
(`semloco.demos.demonstrator`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from semloco.demos.dataset import DemoDataset, DemoWriter, Frame, chunk_paths
from semloco.demos.demonstrator import DemonstratorConfig, ScriptedDemonstrator
from semloco.envs.odometry import imu_yaw_rad
from semloco.robot.profiles import DEFAULT_PROFILE, robot_profile
from semloco.terrain.seeds import DEMONSTRATION, check_in

if TYPE_CHECKING:
    from semloco.terrain.trail import TrailSpec

DEMONSTRATORS = ("scripted", "teleop", "gamepad")


def _existing(root: Path) -> tuple[int, int]:
    """(frames, next walk id) already in a folder, for resuming."""
    if not chunk_paths(root):
        return 0, 0
    ds = DemoDataset(root)
    walks = [c.meta.get("walk_id", -1) for c in ds.chunks(images=False)]
    return len(ds), max(walks) + 1


def writer_looks(root: Path | str) -> str:
    """The range of looks a demonstration folder was recorded under (``"plain"`` when its
    header names none: recorded before the ranges existed)."""
    from semloco.demos.dataset import read_header

    return str(read_header(Path(root)).get("looks", "plain"))


def demonstration_terrain_seed(seed: int, walk_id: int) -> int:
    """The terrain seed walk ``walk_id`` of a `collect` with ``seed`` walks."""
    return seed * 100_003 + walk_id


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
    profile: str = DEFAULT_PROFILE,
    looks: str = "plain",
) -> dict:
    """Walk ``trails`` in turn (each walk a new terrain seed) until ``out`` holds ``frames`` frames.

    An existing folder is resumed: its frames count toward ``frames`` and new walks continue its
    walk numbering. Each walk ends at the trail's end, on a failure, or after
    ``max_walk_frames``. ``profile`` is the simulated robot (`semloco.robot.profiles`; the
    realistic ``"a1"`` by default), recorded in the dataset's info, as is ``looks``, the
    camera's range of looks (`semloco.envs.looks`): ``"train"`` for demonstrations that train,
    ``"heldout"`` only for a validation folder (`semloco.training.bc.train_speed_policy` refuses
    to train on it). Returns `dataset_info`-like counts of what this call recorded.
    """
    out = Path(out)
    specs = _checked(out, trails, frames, demonstrator, seed, profile, looks)
    cfg = config or DemonstratorConfig()
    writer = DemoWriter(
        out,
        image_size,
        chunk_frames,
        info={
            "frame_dt_s": 0.3325, "demonstrator": demonstrator, "config": asdict(cfg), "profile": profile,
            **({} if looks == "plain" else {"looks": looks}),
        },
    )  # fmt: skip

    have, walk_id = _existing(out)
    recorded, failures, walks = 0, 0, 0
    bar = _progress(total=frames, initial=min(have, frames), enabled=progress)
    try:
        while have + recorded < frames:
            walk = _Walk(
                specs[walk_id % len(specs)],
                walk_id,
                seed,
                demonstrator,
                cfg,
                image_size,
                labels,
                profile,
                looks,
            )
            n, failed, stop = _record_walk(
                walk, writer, bar, budget=frames - (have + recorded), max_walk_frames=max_walk_frames
            )
            recorded += n
            failures += failed
            walks += 1
            walk_id += 1
            if stop:
                break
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


def _checked(out: Path, trails, frames: int, demonstrator: str, seed: int, profile: str, looks: str):
    """`collect`'s inputs checked before any work; the trails' specs."""
    from semloco.envs.looks import check_looks
    from semloco.terrain import load_catalogue, load_trail

    if demonstrator not in DEMONSTRATORS:
        raise ValueError(f"demonstrator must be one of {DEMONSTRATORS}, got {demonstrator!r}")
    if frames < 1:
        raise ValueError(f"frames must be ≥ 1, got {frames}")
    if not trails:
        raise ValueError("give at least one trail")
    robot_profile(profile)
    check_looks(looks)
    catalogue = load_catalogue()
    specs = [load_trail(t, catalogue) for t in trails]
    check_in(DEMONSTRATION, demonstration_terrain_seed(seed, 0), f"demonstrations of seed {seed}")
    if (out / "dataset.json").exists() and writer_looks(out) != looks:
        raise ValueError(
            f"{out} was recorded under the {writer_looks(out)!r} looks, not {looks!r}: use another folder"
        )
    return specs


@dataclass(frozen=True)
class _Walk:
    """One walk of `collect`: its trail, number and seeds, and who chooses the speed."""

    spec: TrailSpec
    walk_id: int
    seed: int
    demonstrator: str
    config: DemonstratorConfig
    image_size: tuple[int, int]
    labels: bool
    profile: str = DEFAULT_PROFILE
    looks: str = "plain"

    @property
    def terrain_seed(self) -> int:
        seed = demonstration_terrain_seed(self.seed, self.walk_id)
        return check_in(DEMONSTRATION, seed, f"demonstration walk {self.walk_id}")

    @property
    def reset_seed(self) -> int:
        return self.seed * 7919 + self.walk_id


def _record_walk(
    walk: _Walk, writer: DemoWriter, bar, *, budget: int, max_walk_frames: int | None
) -> tuple[int, bool, bool]:
    """Walk once and record at most ``budget`` frames: (frames recorded, whether the robot
    failed, whether the operator asked to stop)."""
    from semloco.envs.factory import make_terrain_env

    env = make_terrain_env(
        trail=walk.spec,
        image_size=walk.image_size,
        terrain_seed=walk.terrain_seed,
        segmentation=walk.labels,
        profile=walk.profile,
        looks=walk.looks,
    )
    try:
        obs, info = env.reset(seed=walk.reset_seed)
        policy = _operator(env, walk)
        try:
            writer.begin(
                {
                    "trail": walk.spec.name,
                    "walk_id": walk.walk_id,
                    "terrain_seed": walk.terrain_seed,
                    "reset_seed": walk.reset_seed,
                    "demonstrator": walk.demonstrator,
                }
            )
            limit = budget if max_walk_frames is None else min(budget, max_walk_frames)
            n, failed = _record_frames(env, walk.spec, policy, writer, bar, obs, info, limit)
            writer.flush()
            stop = getattr(policy, "done", False)
        finally:
            if hasattr(policy, "close"):
                policy.close()
    finally:
        env.close()
    return n, failed, stop


def _operator(env, walk: _Walk):
    """Who chooses speed and yaw rate on this walk: the scripted demonstrator or a person."""
    from semloco.envs.tasks import LOOK_AHEAD_M

    if walk.demonstrator == "scripted":
        return ScriptedDemonstrator(
            lambda x, env=env: env.world.terrain_at(x, 0.0).max_safe_speed_mps,
            env.timing.skill_dt_s,
            walk.config,
            look_ahead_m=LOOK_AHEAD_M,
            seed=walk.seed * 31 + walk.walk_id,
            class_at=lambda x, env=env: env.world.terrain_at(x, 0.0).name,
        )
    from semloco.demos.teleop import GamepadTeleop, KeyboardTeleop

    return (KeyboardTeleop if walk.demonstrator == "teleop" else GamepadTeleop)(env)


def _record_frames(env, spec: TrailSpec, policy, writer: DemoWriter, bar, obs, info, limit: int):
    """Step the env with the operator's commands, one frame each, until ``limit`` frames, the
    operator stops, the trail ends or the robot fails: (frames recorded, whether it failed)."""
    from semloco.envs.tasks import LOOK_AHEAD_M

    n = 0
    while n < limit:
        speed, yaw = policy(info["x_m"], info["y_m"], imu_yaw_rad(obs["proprio"]))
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
        bar.update(1)
        obs, _, terminated, truncated, info = env.step(np.array([speed, yaw], np.float32))
        if terminated or truncated:
            return n, bool(terminated)
    return n, False


def _progress(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="frame", desc="collect", disable=not enabled)


def summary_json(result: dict) -> str:
    return json.dumps(result, indent=2)
