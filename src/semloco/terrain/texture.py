"""Procedural, seeded terrain textures (uint8 RGB images), one pattern per look.

Every pattern draws from the class's palette (``colors``: base, dark, light) with structure at
the class's ``scale`` (features per texture tile), so two classes differ in colour statistics
*and* in texture structure, and two seeds of one class differ in detail only.

A *mood* (`MOODS`) is what the season and the weather did to a surface, laid over its pattern:
dry ground pales, wet ground darkens and saturates, leaf litter covers it in patches, walking
wears bare, lighter patches into it. `make_texture` applies one, and turns the palette's hue,
for the looks of `semloco.terrain.appearance`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TextureSpec:
    """How a class looks: a pattern name, a palette (base, dark, light RGB) and a feature scale."""

    pattern: str
    colors: tuple[tuple[int, int, int], ...]
    scale: float = 1.0

    def __post_init__(self):
        if len(self.colors) != 3 or any(
            len(c) != 3 or not all(0 <= v <= 255 for v in c) for c in self.colors
        ):
            raise ValueError(f"texture colors must be three RGB triples in 0..255, got {self.colors!r}")
        if not 0.1 <= self.scale <= 64:
            raise ValueError(f"texture scale must be within [0.1, 64], got {self.scale}")


def _smooth_noise(rng: np.random.Generator, size: int, features: float) -> np.ndarray:
    """Tileable noise in [0, 1] with about ``features`` blobs across the image (FFT-filtered)."""
    white = rng.standard_normal((size, size))
    k = np.fft.fftfreq(size)[:, None] ** 2 + np.fft.fftfreq(size)[None, :] ** 2
    sigma = max(features, 0.5) / size
    field = np.real(np.fft.ifft2(np.fft.fft2(white) * np.exp(-k / (2 * sigma**2))))
    field -= field.min()
    return field / max(field.max(), 1e-12)


def _blend(palette: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Map t ∈ [0, 1] through dark → base → light."""
    dark, base, light = palette[1], palette[0], palette[2]
    t = t[..., None]
    low = dark + (base - dark) * np.clip(2 * t, 0, 1)
    return np.where(t < 0.5, low, base + (light - base) * np.clip(2 * t - 1, 0, 1))


def _speckle(rng, size, palette, scale):
    t = 0.6 * _smooth_noise(rng, size, 2 * scale) + 0.4 * rng.random((size, size))
    return _blend(palette, t)


def _mottled(rng, size, palette, scale):
    t = 0.7 * _smooth_noise(rng, size, scale) + 0.3 * _smooth_noise(rng, size, 6 * scale)
    return _blend(palette, t)


def _cells(rng, size, n, jitter=1.0):
    """Voronoi-like cell ids and distance to the nearest seed, for pebbles / stones / slabs."""
    pts = rng.random((n, 2)) * size
    axis = np.arange(size)
    d = np.full((size, size), np.inf)
    d2 = np.full((size, size), np.inf)
    cid = np.zeros((size, size), int)
    for i, (py, px) in enumerate(pts):
        # wrapped distances per row and per column: the plane's distance is their hypot
        dy = np.abs(axis - py)
        dx = np.abs(axis - px)
        dist = np.hypot(np.minimum(dy, size - dy)[:, None], np.minimum(dx, size - dx)[None, :])
        if jitter != 1.0:
            dist *= jitter
        closer = dist < d
        d2 = np.where(closer, d, np.minimum(d2, dist))
        cid[closer] = i
        np.minimum(d, dist, out=d)
    return cid, d, d2


def _pebbles(rng, size, palette, scale):
    n = int(8 * scale * scale)
    cid, d, d2 = _cells(rng, size, n)
    shade = rng.random(n)[cid]
    edge = np.clip((d2 - d) / 3.0, 0, 1)  # dark gaps between pebbles
    t = (0.35 + 0.65 * shade) * edge
    return _blend(palette, t)


def _stones(rng, size, palette, scale):
    n = int(4 * scale * scale)
    cid, d, d2 = _cells(rng, size, n)
    shade = rng.random(n)[cid]
    edge = np.clip((d2 - d) / 6.0, 0, 1)
    grain = _smooth_noise(rng, size, 10 * scale)
    t = (0.25 + 0.55 * shade + 0.2 * grain) * (0.3 + 0.7 * edge)
    return _blend(palette, t)


def _slabs(rng, size, palette, scale):
    t = 0.5 + 0.25 * (_smooth_noise(rng, size, 4) - 0.5) + 0.15 * (rng.random((size, size)) - 0.5)
    joint = max(int(size / max(scale, 1) / 2), 8)
    yy, xx = np.mgrid[0:size, 0:size]
    t = np.where((yy % joint < 2) | (xx % joint < 2), 0.05, t)
    return _blend(palette, t)


def _puddles(rng, size, palette, scale):
    t = _smooth_noise(rng, size, scale)
    wet = t < 0.35
    t = np.where(wet, 0.05 + 0.1 * t, 0.4 + 0.6 * _smooth_noise(rng, size, 5 * scale))
    img = _blend(palette, t)
    img[wet] = img[wet] * 0.7 + np.array([30, 30, 35]) * 0.3  # glossy, darker water
    return img


def _chips(rng, size, palette, scale):
    img = _blend(palette, 0.5 * _smooth_noise(rng, size, 3))
    n = int(60 * scale)
    for _ in range(n):  # elongated wood chips
        y, x = rng.integers(0, size, 2)
        length, angle = rng.integers(4, 12), rng.uniform(0, np.pi)
        colour = _blend(palette, np.array([rng.random()]))[0]
        for s in range(length):
            yy = int(y + s * np.sin(angle)) % size
            xx = int(x + s * np.cos(angle)) % size
            img[yy, xx : xx + 2] = colour
    return img


def _ripples(rng, size, palette, scale):
    yy = np.mgrid[0:size, 0:size][0] / size
    warp = _smooth_noise(rng, size, 2)
    t = 0.5 + 0.35 * np.sin(2 * np.pi * (scale * yy + 0.6 * warp)) + 0.15 * (rng.random((size, size)) - 0.5)
    return _blend(palette, np.clip(t, 0, 1))


def _blades(rng, size, palette, scale, length=(3, 8)):
    img = _blend(palette, 0.4 * _smooth_noise(rng, size, 2) + 0.3)
    n = int(size * size / 6 * scale / 12)
    ys, xs = rng.integers(0, size, n), rng.integers(0, size, n)
    lengths = rng.integers(length[0], length[1], n)
    colours = _blend(palette, rng.random(n))
    leans = rng.integers(-1, 2, n)
    # a blade: a short, mostly vertical stroke of `lengths` pixels; later blades cover earlier
    blade = np.repeat(np.arange(n), lengths)
    step = np.arange(len(blade)) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    pixel = ((ys[blade] - step) % size) * size + (xs[blade] + (step * leans[blade]) // 3) % size
    last = len(pixel) - 1 - np.unique(pixel[::-1], return_index=True)[1]
    img.reshape(-1, 3)[pixel[last]] = colours[blade[last]]
    return img


def _tall_blades(rng, size, palette, scale):
    img = _blades(rng, size, palette, scale, length=(8, 20))
    seeds = _smooth_noise(rng, size, 3) > 0.75  # seed heads
    img[seeds] = img[seeds] * 0.5 + np.array(palette[2]) * 0.5
    return img


PATTERNS = {
    "speckle": _speckle,
    "mottled": _mottled,
    "pebbles": _pebbles,
    "stones": _stones,
    "slabs": _slabs,
    "puddles": _puddles,
    "chips": _chips,
    "ripples": _ripples,
    "blades": _blades,
    "tall_blades": _tall_blades,
}


def _luma(img: np.ndarray) -> np.ndarray:
    return (img @ np.array([0.299, 0.587, 0.114]))[..., None]


def _dry(rng, img):
    """Paler and greyer: dry soil and dead grass reflect more and show less colour."""
    grey = _luma(img)
    return (grey + (img - grey) * rng.uniform(0.6, 0.75)) * rng.uniform(1.08, 1.18)


def _wet(rng, img):
    """Darker and more saturated: water fills the surface's pores (its material also shines)."""
    grey = _luma(img)
    return (grey + (img - grey) * rng.uniform(1.15, 1.3)) * rng.uniform(0.6, 0.72)


def _leafy(rng, img):
    """Fallen leaves over the surface in patches: small ellipses of autumn browns and yellows."""
    size = img.shape[0]
    cover = _smooth_noise(rng, size, 3) > rng.uniform(0.55, 0.7)  # where the litter lies
    colours = np.array([[120, 70, 30], [160, 100, 35], [95, 60, 35], [175, 140, 60], [110, 45, 25]], float)
    dy, dx = np.mgrid[-7:8, -7:8]  # a leaf's neighbourhood (its half length is below 7 px)
    out = img.copy()
    for _ in range(int(size * size / 150)):
        y, x = rng.integers(0, size, 2)
        if not cover[y, x]:
            continue
        a, b, turn = rng.uniform(3, 7), rng.uniform(1.5, 3.5), rng.uniform(0, np.pi)
        u, v = dx * np.cos(turn) + dy * np.sin(turn), -dx * np.sin(turn) + dy * np.cos(turn)
        leaf = (u / a) ** 2 + (v / b) ** 2 < 1
        colour = colours[rng.integers(len(colours))] * rng.uniform(0.8, 1.1)
        out[(y + dy[leaf]) % size, (x + dx[leaf]) % size] = colour
    return out


def _worn(rng, img):
    """Trodden patches: the surface worn lighter and smoother, dusted with soil."""
    size = img.shape[0]
    bare = np.clip((_smooth_noise(rng, size, 3) - 0.55) * 3, 0, 1)[..., None]
    mean = img.reshape(-1, 3).mean(0)
    soil = np.array([150, 130, 105], float) * rng.uniform(0.85, 1.1)
    worn = 0.6 * (1.2 * mean + 0.3 * (img - mean)) + 0.4 * soil  # its own colour, bleached and dusty
    return img * (1 - 0.6 * bare) + worn * 0.6 * bare


MOODS = {"fresh": None, "dry": _dry, "wet": _wet, "leafy": _leafy, "worn": _worn}
"""Mood name → what it does to a texture image (``fresh``: nothing)."""


def turn_hue(img: np.ndarray, degrees: float) -> np.ndarray:
    """Rotate colours about the grey axis by ``degrees`` (grey stays grey, brightness stays)."""
    a = np.radians(degrees)
    k = np.full((3, 3), (1 - np.cos(a)) / 3) + np.cos(a) * np.eye(3)
    s = np.sin(a) / np.sqrt(3)
    k += np.array([[0, -s, s], [s, 0, -s], [-s, s, 0]])
    return img @ k.T


def make_texture(
    spec: TextureSpec, seed: int, size: int = 256, mood: str = "fresh", hue_deg: float = 0.0
) -> np.ndarray:
    """A (size, size, 3) uint8 texture of ``spec``, deterministic in ``seed``, tileable.

    ``mood`` (`MOODS`) lays a season's or weather's change over the pattern and ``hue_deg``
    turns its colours; the defaults give the plain texture, unchanged.
    """
    if spec.pattern not in PATTERNS:
        raise ValueError(f"unknown texture pattern {spec.pattern!r}; known: {sorted(PATTERNS)}")
    if mood not in MOODS:
        raise ValueError(f"unknown texture mood {mood!r}; known: {sorted(MOODS)}")
    rng = np.random.default_rng(seed)
    palette = np.array(spec.colors, dtype=float)
    # per-instance variation: a small random tint and contrast change
    palette = palette * rng.uniform(0.9, 1.1) + rng.uniform(-3, 3, 3)
    img = PATTERNS[spec.pattern](rng, size, palette, spec.scale)
    if MOODS[mood] is not None:
        img = MOODS[mood](np.random.default_rng([seed, 1]), np.clip(img, 0, 255))
    if hue_deg:
        img = turn_hue(img, hue_deg)
    return np.clip(img, 0, 255).astype(np.uint8)
