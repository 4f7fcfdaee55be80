"""Behaviour cloning of the speed policy from demonstrations (paper §4.2).

Loss: MSE between the speed map's region mean and the demonstrator's forward-speed command;
Adam, batch 32, lr 1e-3, 60 epochs. For the frozen kinds (``hidden``, ``class-label``) the
backbone runs once per frame and only the features inside the speed region are kept
(`cache_region_features`, stored next to the demonstrations), so an epoch costs a few
milliseconds of head training. ``scratch`` trains the whole FCHarDNet on the images.

A checkpoint is rewritten (atomically) after every epoch with the optimiser and RNG state;
``resume=True`` continues from it.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from semloco.demos.dataset import DatasetError, DemoDataset
from semloco.perception.checkpoint import CheckpointError, load_checkpoint, resolve_device
from semloco.perception.fchardnet import FCHarDNet
from semloco.perception.policy import EMBEDDINGS, SpeedPolicy, feature_channels
from semloco.perception.segload import load_backbone
from semloco.perception.speed_head import SPEED_CLIP_MPS, SpeedHead
from semloco.terrain.rugd import NUM_RUGD_CLASSES


@dataclass(frozen=True)
class TrainConfig:
    """Behaviour-cloning recipe (defaults: the paper's)."""

    embedding: str = "hidden"
    epochs: int = 60
    batch_size: int = 32
    lr: float = 1e-3
    seed: int = 0
    scratch_input_scale: float = 1.0
    """``scratch`` only: input resize (0.5 on a CPU)."""
    scratch_crop_top_frac: float = 0.0
    """``scratch`` only: drop this top fraction of rows (0.5 on a CPU; the region is the bottom quarter)."""
    max_frames: int | None = None
    """Use at most this many training frames (evenly spread), for reduced-size runs."""

    def __post_init__(self):
        if self.embedding not in EMBEDDINGS:
            raise ValueError(f"embedding must be one of {EMBEDDINGS}, got {self.embedding!r}")
        if self.epochs < 1 or self.batch_size < 1 or not self.lr > 0:
            raise ValueError(
                "epochs and batch_size must be ≥ 1 and lr > 0, got "
                f"{self.epochs}, {self.batch_size}, {self.lr}"
            )


def _file_digest(path: Path) -> str:
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:12]


def _policy_for(cfg: TrainConfig, segmentation: Path | None, image_size, device) -> SpeedPolicy:
    if cfg.embedding == "scratch":
        torch.manual_seed(cfg.seed)
        backbone = FCHarDNet(NUM_RUGD_CLASSES)
        scale, crop = cfg.scratch_input_scale, cfg.scratch_crop_top_frac
    else:
        if segmentation is None:
            raise ValueError(f"embedding {cfg.embedding!r} needs a pre-trained segmentation checkpoint")
        backbone = load_backbone(segmentation)
        backbone.requires_grad_(False)
        scale, crop = 1.0, 0.0
    torch.manual_seed(cfg.seed + 1)
    head = SpeedHead(feature_channels(cfg.embedding))
    return SpeedPolicy(backbone, head, cfg.embedding, image_size, scale, crop).to(device)


def _subsample(n: int, max_frames: int | None) -> np.ndarray:
    if max_frames is None or max_frames >= n:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_frames).round().astype(int))


@torch.inference_mode()
def cache_region_features(
    demos: Path | str,
    policy: SpeedPolicy,
    segmentation: Path,
    cache_dir: Path | None = None,
    progress: bool = True,
    batch: int = 16,
) -> tuple[np.ndarray, np.ndarray]:
    """(N, P, C) float16 features of the P region pixels of every frame, and (N,) commands.

    The backbone's hidden features are cached in ``cache_dir`` (default ``DEMOS/cache``) as
    ``hidden-<checkpoint digest>.npz``; a cache with another frame count is rebuilt. The
    ``class-label`` features are derived from that cache (the classifier is a 1×1 convolution
    on the same pixels), so both frozen kinds share one pass of the backbone.
    """
    from tqdm import tqdm

    ds = DemoDataset(demos)
    cache_dir = Path(cache_dir) if cache_dir else ds.root / "cache"
    cache = cache_dir / f"hidden-{_file_digest(Path(segmentation))}.npz"
    n = len(ds)
    features = speed = None
    if cache.exists():
        with np.load(cache) as z:
            if len(z["speed"]) == n:
                features, speed = z["features"], z["speed"]
    if features is None:
        policy.eval()
        feats, speeds = [], []
        bar = tqdm(total=n, desc="embed", unit="frame", disable=not progress)
        dev = next(policy.head.parameters()).device
        for chunk in ds.chunks(images=True):
            images = chunk.arrays["image"]
            for i in range(0, len(images), batch):
                x = policy.prepare(torch.from_numpy(images[i : i + batch])).to(dev)
                f = policy.backbone.embed(x)
                mask = policy.region_mask(tuple(f.shape[2:])).to(dev)
                feats.append(f[:, :, mask].permute(0, 2, 1).half().cpu().numpy())
                bar.update(len(x))
            speeds.append(chunk.arrays["speed_cmd_mps"])
        bar.close()
        features, speed = np.concatenate(feats), np.concatenate(speeds).astype(np.float32)
        cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_name(cache.name + ".tmp.npz")
        np.savez(tmp, features=features, speed=speed)
        tmp.replace(cache)
    if policy.embedding == "class-label":
        conv = policy.backbone.classifier
        w, b = conv.weight[:, :, 0, 0].detach().cpu().numpy(), conv.bias.detach().cpu().numpy()
        labels = np.concatenate(
            [(f.astype(np.float32) @ w.T + b).argmax(-1) for f in np.array_split(features, 64)]
        )
        features = np.eye(NUM_RUGD_CLASSES, dtype=np.float16)[labels]
    return features, speed


def _load_images(demos: Path | str, keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Images and commands of the frames ``keep`` (all by default)."""
    data = DemoDataset(demos).select(keep)
    return data["image"], data["speed_cmd_mps"].astype(np.float32)


def r_squared(predicted: np.ndarray, reference: np.ndarray) -> float:
    """Coefficient of determination of ``predicted`` against ``reference`` (NaN if constant)."""
    ss_tot = float(np.sum((reference - reference.mean()) ** 2))
    return 1.0 - float(np.sum((predicted - reference) ** 2)) / ss_tot if ss_tot > 0 else float("nan")


def train_speed_policy(
    demos: Path | str,
    out: Path | str,
    config: TrainConfig | None = None,
    val_demos: Path | str | None = None,
    segmentation: Path | str | None = None,
    device: str = "auto",
    resume: bool = False,
    progress: bool = True,
    cache_dir: Path | str | None = None,
    tensorboard_dir: Path | str | None = None,
) -> dict:
    """Train a speed policy by behaviour cloning; write it to ``out``; return its metrics.

    ``val_demos`` (a demonstration folder from another trail, as in the paper) gives the
    validation MSE after every epoch; the final epoch's is ``val_mse``.
    """
    from tqdm import tqdm

    cfg = config or TrainConfig()
    dev = resolve_device(device)
    out = Path(out)
    seg = Path(segmentation) if segmentation else None
    train_ds = DemoDataset(demos)
    val_ds = DemoDataset(val_demos) if val_demos else None
    if val_ds is not None and val_ds.image_size != train_ds.image_size:
        raise DatasetError(
            f"{val_demos}: images {val_ds.image_size} differ from {demos}'s {train_ds.image_size}"
        )
    policy = _policy_for(cfg, seg, train_ds.image_size, dev)
    frozen = cfg.embedding != "scratch"
    if frozen:
        train_x, train_y = cache_region_features(demos, policy, seg, cache_dir, progress)
        keep = _subsample(len(train_y), cfg.max_frames)
        train_x, train_y = torch.from_numpy(train_x[keep]), torch.from_numpy(train_y[keep])
        if val_ds is not None:
            vx, vy = cache_region_features(val_demos, policy, seg, cache_dir, progress)
            val_x, val_y = torch.from_numpy(vx), torch.from_numpy(vy)
    else:
        n = len(train_ds)
        train_x, train_y = _load_images(demos, _subsample(n, cfg.max_frames))
        train_x, train_y = torch.from_numpy(train_x), torch.from_numpy(train_y)
        if val_ds is not None:
            vx, vy = _load_images(val_demos)
            val_x, val_y = torch.from_numpy(vx), torch.from_numpy(vy)
    if not (resume and out.exists()):
        # start the head at the mean command: the loss then begins at the data's variance
        with torch.no_grad():
            policy.head.mlp[-1].bias.fill_(float(train_y.float().mean()))
    params = list(policy.head.parameters()) + ([] if frozen else list(policy.backbone.parameters()))
    opt = torch.optim.Adam(params, lr=cfg.lr)
    g = torch.Generator().manual_seed(cfg.seed)
    start, history = 0, []
    meta = {
        "config": json.loads(json.dumps(asdict(cfg))),
        "demos": str(demos),
        "val_demos": str(val_demos) if val_demos else None,
        "segmentation": str(seg) if seg else None,
    }
    if resume and out.exists():
        ck = load_checkpoint(out, "speed-policy", map_location=dev)
        old = dict(ck.get("config", {}))
        new = dict(meta["config"])
        old.pop("epochs", None), new.pop("epochs")
        if old != new or ck.get("embedding") != cfg.embedding:
            raise CheckpointError(f"{out}: trained with another recipe {old}; cannot resume with {new}")
        policy.backbone.load_state_dict(ck["backbone"])
        policy.head.load_state_dict(ck["head"])
        opt.load_state_dict(ck["optimizer"])
        g.set_state(ck["rng_state"])
        start, history = ck["epoch"], ck["history"]
    elif out.exists():
        raise FileExistsError(
            f"{out} exists: pass resume=True (--resume) to continue it, or choose another --out"
        )

    def head_loss(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        # x: (B, P, C) region features → per-pixel head → region mean
        s = policy.head.mlp(x.float().permute(0, 2, 1)[..., None])[:, 0, :, 0].mean(1)
        return torch.mean((s - y) ** 2)

    def batch_loss(x, y):
        if frozen:
            return head_loss(x.to(dev), y.to(dev))
        _, s = policy(x)
        return torch.mean((s - y.to(dev)) ** 2)

    @torch.inference_mode()
    def val_mse() -> float | None:
        if val_ds is None:
            return None
        policy.eval()
        total = 0.0
        for i in range(0, len(val_y), 64):
            total += float(batch_loss(val_x[i : i + 64], val_y[i : i + 64])) * len(val_y[i : i + 64])
        return round(total / len(val_y), 6)

    from semloco.perception.logs import MetricsLog

    log = MetricsLog(out.with_suffix(".log.jsonl"), tensorboard_dir)
    t0 = time.perf_counter()
    n = len(train_y)
    steps = math.ceil(n / cfg.batch_size)
    metrics = history[-1] if history else {}
    for epoch in range(start, cfg.epochs):
        policy.train()
        if frozen:
            policy.backbone.eval()  # frozen batch-norm statistics
        order = torch.randperm(n, generator=g)
        losses = []
        bar = tqdm(
            range(steps),
            desc=f"train {cfg.embedding} {epoch + 1}/{cfg.epochs}",
            leave=False,
            disable=not progress or frozen,
        )
        for s in bar:
            idx = order[s * cfg.batch_size : (s + 1) * cfg.batch_size]
            if not frozen and len(idx) < 2:
                continue
            loss = batch_loss(train_x[idx], train_y[idx])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append(loss.item())
        metrics = {"epoch": epoch + 1, "train_mse": round(float(np.mean(losses)), 6), "val_mse": val_mse()}
        history.append(metrics)
        log.write(epoch + 1, metrics)
        policy.save(
            out,
            optimizer=opt.state_dict(),
            rng_state=g.get_state(),
            epoch=epoch + 1,
            history=history,
            metrics=metrics,
            **meta,
        )
        if progress and (frozen is False or (epoch + 1) % 10 == 0 or epoch + 1 == cfg.epochs):
            print(
                f"{cfg.embedding} epoch {epoch + 1}: train MSE {metrics['train_mse']:.4f}  "
                f"val MSE {metrics['val_mse']}",
                flush=True,
            )
    return {
        **metrics,
        "frames": n,
        "seconds": round(time.perf_counter() - t0, 2),
        "out": str(out),
        "embedding": cfg.embedding,
    }


def segment_r2(policy: SpeedPolicy, demos: Path | str, progress: bool = False) -> dict:
    """Per-segment mean speed of the policy vs the demonstrator on a demonstration folder.

    Frames are grouped by (walk, trail segment under the look-ahead point); R² of the policy's
    per-segment mean command against the demonstrator's, plus the per-segment table.
    """
    from tqdm import tqdm

    ds = DemoDataset(demos)
    rows: dict[tuple, list] = {}
    for chunk in tqdm(list(ds.chunks(images=True)), desc="evaluate", disable=not progress):
        pred = policy.predict(chunk.arrays["image"])
        names = chunk.terrain_names("terrain_ahead")
        for k in range(len(chunk)):
            key = (chunk.meta.get("walk_id", -1), int(chunk.arrays["segment"][k]))
            r = rows.setdefault(key, [names[k], [], []])
            r[1].append(float(chunk.arrays["speed_cmd_mps"][k]))
            r[2].append(float(pred[k]))
    demo = np.array([np.mean(np.clip(r[1], *SPEED_CLIP_MPS)) for r in rows.values()])
    pol = np.array([np.mean(r[2]) for r in rows.values()])
    r2 = r_squared(pol, demo)
    return {
        "r2": round(r2, 4),
        "segments": [
            {
                "walk": int(k[0]),
                "segment": k[1],
                "terrain": r[0],
                "frames": len(r[1]),
                "demonstrator_mps": round(float(d), 4),
                "policy_mps": round(float(p), 4),
            }
            for (k, r), d, p in zip(rows.items(), demo, pol, strict=True)
        ],
    }


def closed_loop_r2(
    policy: SpeedPolicy, demos: Path | str, trail: str | None = None, seed: int = 0, progress: bool = False
) -> dict:
    """Walk ``trail`` (default: the demonstrations' trail) with the policy choosing the speed
    from the camera, and compare its per-segment mean command with the demonstrator's
    per-segment mean over the demonstration folder (R² over segments). Failures are counted
    and the robot put back on its feet, as in the paper."""
    from tqdm import tqdm

    from semloco.envs.a1_terrain import LOOK_AHEAD_M, A1TerrainEnv
    from semloco.envs.wrappers import RecoverFromFailures

    data = DemoDataset(demos).load(images=False)
    trail = trail or str(data["trail"][0])
    w, h = policy.image_size
    env = RecoverFromFailures(A1TerrainEnv(trail=trail, image_size=(w, h), terrain_seed=10_000 + seed))
    base = env.unwrapped
    spec = base.trail
    by_seg: dict[int, list[float]] = {}
    try:
        obs, info = env.reset(seed=seed)
        bar = tqdm(total=round(spec.length_m), unit="m", desc="closed loop", disable=not progress)
        done = False
        while not done:
            speed = policy(obs["image"])
            seg = int(spec.segment_index(min(info["x_m"] + LOOK_AHEAD_M, spec.length_m - 1e-6)))
            by_seg.setdefault(seg, []).append(speed)
            obs, _, terminated, truncated, info = env.step(np.array([speed, 0.0], np.float32))
            done = terminated or truncated
            bar.n = round(info["distance_m"])
            bar.refresh()
        bar.close()
        failures, time_s, failure_log = info["failures"], info["time_s"], info["failure_log"]
    finally:
        env.close()
    demo_seg = {}
    for s in np.unique(data["segment"]):
        demo_seg[int(s)] = float(
            np.mean(np.clip(data["speed_cmd_mps"][data["segment"] == s], *SPEED_CLIP_MPS))
        )
    segs = sorted(set(by_seg) & set(demo_seg))
    d = np.array([demo_seg[s] for s in segs])
    p = np.array([np.mean(by_seg[s]) for s in segs])
    return {
        "trail": spec.name,
        "r2": round(r_squared(p, d), 4),
        "failures": int(failures),
        "failure_log": [{k: f[k] for k in ("kind", "reason", "x_m")} for f in failure_log],
        "time_s": round(float(time_s), 1),
        "segments": [
            {
                "segment": s,
                "terrain": spec.segments[s].terrain,
                "demonstrator_mps": round(float(a), 4),
                "policy_mps": round(float(b), 4),
            }
            for s, a, b in zip(segs, d, p, strict=True)
        ],
    }
