"""Minimal image output: PNG encoding with the standard library only (no Pillow needed)."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of an (H, W, 3) or (H, W) uint8 image."""
    img = np.ascontiguousarray(image)
    if img.dtype != np.uint8 or img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] != 3):
        raise ValueError(f"encode_png needs (H, W) or (H, W, 3) uint8, got {img.dtype} {img.shape}")
    h, w = img.shape[:2]
    color = 2 if img.ndim == 3 else 0
    rows = img.reshape(h, -1)
    raw = np.concatenate([np.zeros((h, 1), np.uint8), rows], axis=1).tobytes()  # filter 0 per row

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", w, h, 8, color, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )


def write_png(path: Path | str, image: np.ndarray) -> Path:
    """Write ``image`` as a PNG file (parent folders are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(encode_png(image))
    return path


class ImageReadError(ValueError):
    """An image file that cannot be decoded, with the path and the reason."""


def _unfilter(raw: np.ndarray, h: int, stride: int, bpp: int) -> np.ndarray:
    """Undo PNG's per-row filters (types 0–4) on the decompressed scanlines."""
    rows = raw.reshape(h, stride + 1)
    kinds, data = rows[:, 0], rows[:, 1:].astype(np.int32)
    out = np.zeros((h, stride), np.int32)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        line, kind = data[y], kinds[y]
        if kind == 0:
            cur = line
        elif kind == 1:  # Sub: a running sum per byte lane
            cur = np.cumsum(line.reshape(-1, bpp), axis=0).reshape(-1) & 0xFF
        elif kind == 2:
            cur = (line + prev) & 0xFF
        elif kind in (3, 4):  # Average / Paeth depend on the left neighbour: per pixel
            cur = np.zeros(stride, np.int32)
            for x in range(0, stride, bpp):
                a = cur[x - bpp : x] if x else np.zeros(bpp, np.int32)
                b = prev[x : x + bpp]
                if kind == 3:
                    pred = (a + b) // 2
                else:
                    c = prev[x - bpp : x] if x else np.zeros(bpp, np.int32)
                    p = a + b - c
                    pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - c)
                    pred = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
                cur[x : x + bpp] = (line[x : x + bpp] + pred) & 0xFF
        else:
            raise ImageReadError(f"unknown PNG filter type {kind}")
        out[y] = cur
        prev = cur
    return out.astype(np.uint8)


def decode_png(data: bytes, source: str = "<bytes>") -> np.ndarray:
    """(H, W, 3) or (H, W) uint8 image from 8-bit non-interlaced PNG bytes (grey, RGB, RGBA,
    palette); alpha is dropped. Use `read_image` for files (it prefers Pillow when installed)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ImageReadError(f"{source}: not a PNG file")
    pos, idat, palette, header = 8, [], None, None
    try:
        while pos < len(data):
            (length,) = struct.unpack(">I", data[pos : pos + 4])
            kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
            pos += 12 + length
            if kind == b"IHDR":
                header = struct.unpack(">IIBBBBB", body)
            elif kind == b"PLTE":
                palette = np.frombuffer(body, np.uint8).reshape(-1, 3)
            elif kind == b"IDAT":
                idat.append(body)
            elif kind == b"IEND":
                break
        if header is None:
            raise ImageReadError(f"{source}: PNG without IHDR")
        w, h, depth, color, _, _, interlace = header
        channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}.get(color)
        if depth != 8 or interlace or channels is None:
            raise ImageReadError(
                f"{source}: only 8-bit non-interlaced PNGs are decoded without Pillow "
                f"(bit depth {depth}, colour type {color}, interlace {interlace}); pip install pillow"
            )
        raw = np.frombuffer(zlib.decompress(b"".join(idat)), np.uint8)
        img = _unfilter(raw, h, w * channels, channels).reshape(h, w, channels)
    except (struct.error, zlib.error, ValueError) as err:
        if isinstance(err, ImageReadError):
            raise
        raise ImageReadError(f"{source}: corrupt PNG ({err})") from err
    if color == 3:
        if palette is None:
            raise ImageReadError(f"{source}: palette PNG without PLTE")
        return palette[img[..., 0]]
    if color in (0, 4):
        return img[..., 0]
    return img[..., :3]


def read_image(path: Path | str) -> np.ndarray:
    """Read an image file as uint8 (H, W, 3) (or (H, W) for grey): Pillow if installed, else
    the built-in PNG decoder."""
    path = Path(path)
    try:
        from PIL import Image
    except ImportError:
        Image = None
    if Image is not None:
        try:
            with Image.open(path) as im:
                arr = np.asarray(im.convert("RGB") if im.mode not in ("L", "RGB") else im)
            return arr.astype(np.uint8)
        except OSError as err:
            raise ImageReadError(f"{path}: cannot read image ({err})") from err
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ImageReadError(f"{path}: cannot read image ({err})") from err
    return decode_png(data, str(path))
