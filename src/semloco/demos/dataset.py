"""The on-disk demonstration format: a folder of versioned, atomically written episode chunks.

Layout::

    DIR/
      dataset.json              format name + version, image size, field list, creation info
      episodes/
        ep_000000.npz           one chunk of one walk (at most ``chunk_frames`` frames)
        ep_000001.npz
        ...

Each chunk is a NumPy ``.npz`` (no extra dependency; readable from any language with a zip
and ``.npy`` reader) holding, for its T frames (one per skill period, 3 Hz):

==========================  ===================  ==============================================
key                         shape / dtype        content
==========================  ===================  ==============================================
image                       (T, H, W, 3) uint8   front camera RGB seen when the command was chosen
labels                      (T, H, W) uint8      RUGD id per pixel (segmentation render)
speed_cmd_mps               (T,) float32         forward-speed command chosen for this frame
yaw_cmd_rps                 (T,) float32         yaw-rate command
proprio                     (T, 38) float32      the env's ``proprio`` observation
time_s, x_m, y_m            (T,) float64         episode time, trail position
terrain, terrain_ahead      (T,) int16           index into ``meta["terrain_names"]``
max_safe_speed_ahead_mps    (T,) float32         privileged: the class-ahead's safe speed
segment                     (T,) int16           trail segment index under the look-ahead point
meta                        () str (JSON)        format version, trail, seeds, demonstrator, walk/chunk ids
==========================  ===================  ==============================================

A chunk is written to a temporary name and renamed into place, so a crash loses at most the
chunk being recorded, and readers never see half a file. ``dataset.json`` carries
``format_version``; readers refuse versions they do not know and name unreadable chunks.
"""

from __future__ import annotations

import json
import os
import time
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FORMAT_NAME = "semloco-demos"
FORMAT_VERSION = 1

FRAME_FIELDS: dict[str, tuple[str, int]] = {
    # name: (dtype, number of per-frame dimensions beyond T; -1 = image-shaped)
    "image": ("uint8", -1),
    "labels": ("uint8", -1),
    "speed_cmd_mps": ("float32", 0),
    "yaw_cmd_rps": ("float32", 0),
    "proprio": ("float32", 1),
    "time_s": ("float64", 0),
    "x_m": ("float64", 0),
    "y_m": ("float64", 0),
    "terrain": ("int16", 0),
    "terrain_ahead": ("int16", 0),
    "max_safe_speed_ahead_mps": ("float32", 0),
    "segment": ("int16", 0),
}


class DatasetError(ValueError):
    """A demonstration folder or chunk that cannot be used, with the reason and the path."""


@dataclass
class Frame:
    """One recorded frame (the values of `FRAME_FIELDS` for a single time step)."""

    image: np.ndarray
    speed_cmd_mps: float
    yaw_cmd_rps: float
    proprio: np.ndarray
    time_s: float
    x_m: float
    y_m: float
    terrain: str
    terrain_ahead: str
    max_safe_speed_ahead_mps: float
    segment: int
    labels: np.ndarray | None = None


@dataclass
class DemoWriter:
    """Appends frames to a demonstration folder, one atomically written chunk at a time.

    Parameters
    ----------
    root : the dataset folder (created if missing; an existing one is appended to after its
        header is checked to match ``image_size``).
    image_size : (width, height) of every image.
    chunk_frames : frames per chunk file; a crash loses at most this many.
    info : extra JSON-able metadata stored in ``dataset.json`` when the folder is created.
    """

    root: Path
    image_size: tuple[int, int]
    chunk_frames: int = 200
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self.root = Path(self.root)
        if self.chunk_frames < 1:
            raise ValueError(f"chunk_frames must be ≥ 1, got {self.chunk_frames}")
        header = self.root / "dataset.json"
        if header.exists():
            existing = read_header(self.root)
            if tuple(existing["image_size"]) != tuple(self.image_size):
                raise DatasetError(
                    f"{self.root}: holds {tuple(existing['image_size'])} images, cannot append "
                    f"{tuple(self.image_size)}"
                )
        else:
            self.root.mkdir(parents=True, exist_ok=True)
            _atomic_write_bytes(
                header,
                json.dumps(
                    {
                        "format": FORMAT_NAME,
                        "format_version": FORMAT_VERSION,
                        "image_size": list(self.image_size),
                        "fields": list(FRAME_FIELDS),
                        "created_unix_s": round(time.time(), 3),
                        **self.info,
                    },
                    indent=2,
                ).encode(),
            )
        (self.root / "episodes").mkdir(exist_ok=True)
        for stale in (self.root / "episodes").glob("*.tmp*"):
            stale.unlink()  # a chunk a crashed run never finished
        self._next_index = len(chunk_paths(self.root))
        self._frames: list[Frame] = []
        self._meta: dict = {}

    def begin(self, meta: dict) -> None:
        """Start a new walk; ``meta`` (trail, seeds, demonstrator …) goes into each of its chunks."""
        self.flush()
        self._meta = dict(meta)
        self._chunk_in_walk = 0

    def append(self, frame: Frame) -> None:
        w, h = self.image_size
        if frame.image.shape != (h, w, 3) or frame.image.dtype != np.uint8:
            raise DatasetError(
                f"frame image must be ({h}, {w}, 3) uint8, got {frame.image.shape} {frame.image.dtype}"
            )
        self._frames.append(frame)
        if len(self._frames) >= self.chunk_frames:
            self.flush()

    def flush(self) -> Path | None:
        """Write the buffered frames as one chunk (nothing if the buffer is empty)."""
        if not self._frames:
            return None
        frames, self._frames = self._frames, []
        names = sorted({f.terrain for f in frames} | {f.terrain_ahead for f in frames})
        index = {n: i for i, n in enumerate(names)}
        w, h = self.image_size
        arrays = {
            "image": np.stack([f.image for f in frames]),
            "labels": np.stack(
                [f.labels if f.labels is not None else np.zeros((h, w), np.uint8) for f in frames]
            ).astype(np.uint8),
            "speed_cmd_mps": np.array([f.speed_cmd_mps for f in frames], np.float32),
            "yaw_cmd_rps": np.array([f.yaw_cmd_rps for f in frames], np.float32),
            "proprio": np.stack([np.asarray(f.proprio, np.float32) for f in frames]),
            "time_s": np.array([f.time_s for f in frames], np.float64),
            "x_m": np.array([f.x_m for f in frames], np.float64),
            "y_m": np.array([f.y_m for f in frames], np.float64),
            "terrain": np.array([index[f.terrain] for f in frames], np.int16),
            "terrain_ahead": np.array([index[f.terrain_ahead] for f in frames], np.int16),
            "max_safe_speed_ahead_mps": np.array([f.max_safe_speed_ahead_mps for f in frames], np.float32),
            "segment": np.array([f.segment for f in frames], np.int16),
        }
        meta = {
            **self._meta,
            "format_version": FORMAT_VERSION,
            "terrain_names": names,
            "has_labels": all(f.labels is not None for f in frames),
            "chunk_in_walk": getattr(self, "_chunk_in_walk", 0),
        }
        self._chunk_in_walk = meta["chunk_in_walk"] + 1
        path = self.root / "episodes" / f"ep_{self._next_index:06d}.npz"
        tmp = path.with_suffix(f".tmp{os.getpid()}.npz")
        np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **arrays)
        _fsync(tmp)
        os.replace(tmp, path)
        self._next_index += 1
        return path

    def close(self) -> None:
        self.flush()


def _fsync(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_bytes(data)
    _fsync(tmp)
    os.replace(tmp, path)


def read_header(root: Path | str) -> dict:
    """``dataset.json`` of a demonstration folder, checked for format and version."""
    root = Path(root)
    header = root / "dataset.json"
    if not root.is_dir():
        raise DatasetError(f"{root}: no such demonstration folder")
    if not header.exists():
        raise DatasetError(f"{root}: not a demonstration folder (no dataset.json)")
    try:
        data = json.loads(header.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise DatasetError(f"{header}: unreadable header ({err})") from err
    if data.get("format") != FORMAT_NAME:
        raise DatasetError(f"{header}: format {data.get('format')!r} is not {FORMAT_NAME!r}")
    if data.get("format_version") != FORMAT_VERSION:
        raise DatasetError(
            f"{header}: format_version {data.get('format_version')!r} not supported "
            f"(this semloco reads version {FORMAT_VERSION})"
        )
    return data


def chunk_paths(root: Path | str) -> list[Path]:
    return sorted((Path(root) / "episodes").glob("ep_[0-9][0-9][0-9][0-9][0-9][0-9].npz"))


@dataclass
class Chunk:
    """One loaded chunk: its arrays (see the module table) and its ``meta`` dict."""

    path: Path
    arrays: dict[str, np.ndarray]
    meta: dict

    def __len__(self) -> int:
        return len(self.arrays["speed_cmd_mps"])

    def terrain_names(self, key: str = "terrain_ahead") -> list[str]:
        names = self.meta["terrain_names"]
        return [names[i] for i in self.arrays[key]]


class DemoDataset:
    """Read access to a demonstration folder.

    ``len(ds)`` is the number of frames; `chunks` yields `Chunk` objects; `load` returns every
    frame's fields concatenated (images optional, since they dominate memory).
    """

    def __init__(self, root: Path | str):
        self.root = Path(root)
        self.header = read_header(self.root)
        self.image_size = tuple(self.header["image_size"])
        self.paths = chunk_paths(self.root)
        if not self.paths:
            raise DatasetError(f"{self.root}: holds no frames (episodes/ has no chunk files)")
        self._lengths: list[int] | None = None

    def read_chunk(self, path: Path, images: bool = True) -> Chunk:
        try:
            with np.load(path, allow_pickle=False) as z:
                keys = [k for k in FRAME_FIELDS if images or k not in ("image", "labels")]
                missing = [k for k in (*FRAME_FIELDS, "meta") if k not in z.files]
                if missing:
                    raise DatasetError(f"{path}: chunk lacks {missing}")
                arrays = {k: z[k] for k in keys}
                meta = json.loads(str(z["meta"]))
        except DatasetError:
            raise
        except (OSError, ValueError, zipfile.BadZipFile, EOFError, json.JSONDecodeError) as err:
            raise DatasetError(f"{path}: corrupt chunk ({type(err).__name__}: {err})") from err
        if meta.get("format_version") != FORMAT_VERSION:
            raise DatasetError(f"{path}: chunk format_version {meta.get('format_version')!r} unsupported")
        n = len(arrays["speed_cmd_mps"])
        bad = [k for k, a in arrays.items() if len(a) != n]
        if bad:
            raise DatasetError(f"{path}: fields {bad} do not have {n} frames")
        if images:
            w, h = self.image_size
            if arrays["image"].shape[1:] != (h, w, 3):
                raise DatasetError(f"{path}: images {arrays['image'].shape[1:]} differ from ({h}, {w}, 3)")
        return Chunk(path, arrays, meta)

    def chunks(self, images: bool = True) -> Iterator[Chunk]:
        for p in self.paths:
            yield self.read_chunk(p, images=images)

    def __len__(self) -> int:
        if self._lengths is None:
            self._lengths = [len(c) for c in self.chunks(images=False)]
        return sum(self._lengths)

    def select(
        self, indices: np.ndarray | None = None, keys=("image", "speed_cmd_mps")
    ) -> dict[str, np.ndarray]:
        """``keys`` of the frames at ``indices`` (all when None), read chunk by chunk so a few
        frames never cost the whole folder's memory."""
        keep = None if indices is None else np.asarray(indices)
        if keep is not None and keep.size and keep.dtype.kind not in "iu":
            raise ValueError(
                f"select: indices must be whole frame numbers, got {indices!r} (pass the fields as keys=)"
            )
        parts: dict[str, list] = {k: [] for k in keys}
        start = 0
        for chunk in self.chunks(images=any(k in ("image", "labels") for k in keys)):
            n = len(chunk)
            sel = np.arange(n) if keep is None else keep[(keep >= start) & (keep < start + n)] - start
            for k in keys:
                parts[k].append(chunk.arrays[k][sel])
            start += n
        return {k: np.concatenate(v) for k, v in parts.items()}

    def sample(self, count: int, keys=("image", "speed_cmd_mps")) -> dict[str, np.ndarray]:
        """``count`` frames spread evenly over the folder (see `select`)."""
        n = len(self)
        return self.select(np.unique(np.linspace(0, n - 1, min(count, n)).round().astype(int)), keys)

    def load(self, images: bool = False) -> dict[str, np.ndarray]:
        """Every frame's fields concatenated; terrain fields as names; plus ``walk``/``trail``."""
        parts: dict[str, list] = {}
        for c in self.chunks(images=images):
            for k, a in c.arrays.items():
                if k in ("terrain", "terrain_ahead"):
                    a = np.array(c.terrain_names(k), dtype=object)
                parts.setdefault(k, []).append(a)
            parts.setdefault("walk", []).append(np.full(len(c), c.meta.get("walk_id", -1)))
            parts.setdefault("trail", []).append(np.full(len(c), c.meta.get("trail", ""), dtype=object))
        return {k: np.concatenate(v) for k, v in parts.items()}


def dataset_info(root: Path | str, bins_mps: tuple[float, ...] = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0)) -> dict:
    """Summary of a demonstration folder: frames, walks, trails, terrain mix, speed histogram."""
    ds = DemoDataset(root)
    data = ds.load(images=False)
    speeds = data["speed_cmd_mps"]
    names, counts = np.unique(data["terrain_ahead"].astype(str), return_counts=True)
    hist, edges = np.histogram(np.clip(speeds, bins_mps[0], bins_mps[-1]), bins=np.array(bins_mps))
    walks = {(t, w) for t, w in zip(data["trail"], data["walk"], strict=True)}
    return {
        "path": str(ds.root),
        "format_version": ds.header["format_version"],
        "image_size": list(ds.image_size),
        "frames": len(speeds),
        "chunks": len(ds.paths),
        "walks": len(walks),
        "trails": sorted(set(data["trail"].astype(str))),
        "duration_s": round(float(len(speeds) * ds.header.get("frame_dt_s", 1 / 3)), 1),
        "terrain_mix": {n: int(c) for n, c in zip(names, counts, strict=True)},
        "speed_mean_mps": round(float(speeds.mean()), 4),
        "speed_histogram": {
            f"{lo:.2f}-{hi:.2f}": int(c) for lo, hi, c in zip(edges[:-1], edges[1:], hist, strict=True)
        },
        "speed_by_terrain_mps": {
            n: round(float(speeds[data["terrain_ahead"] == n].mean()), 4) for n in names
        },
    }
