"""``semloco bench looks``: does a terrain class's look predict the class?

Renders the front camera over every class (a trail with one stretch per class, built with a
given terrain seed), cuts the crop the speed policy looks at (the bottom trapezoid's bounding
box, ≈ 0.5–0.9 m ahead), and trains a small softmax classifier on colour-histogram and
texture-energy features from renders with some seeds; accuracy is measured on renders with
*other* seeds (other bumps, texture instances and tints).

Under a range of looks (`semloco.envs.looks`) the classifier is trained on the training range
(never on held-out looks) and, for ``looks="heldout"``, tested on both ranges, so held-out
accuracy stands beside the accuracy on unseen seeds of the looks it was trained on. A crop
is the frame the camera delivers (exposure settled on the view, white balance, noise, JPEG;
the robot stands, so no motion blur).
"""

from __future__ import annotations

import time

import numpy as np

from semloco.terrain import Segment, TrailSpec, load_catalogue

STRETCH_M = 6.0


def class_trail(names: list[str]) -> TrailSpec:
    """A trail with one 6 m stretch of every class, in order."""
    return TrailSpec("all_classes", tuple(Segment(n, STRETCH_M) for n in names))


def crop_features(rgb: np.ndarray) -> np.ndarray:
    """Features of the ground crop: 4×4×4 colour histogram, channel statistics, texture energy."""
    h, w, _ = rgb.shape
    crop = rgb[int(0.78 * h) :, int(0.3 * w) : int(0.7 * w)].astype(np.float32) / 255.0
    q = np.minimum((crop * 4).astype(int), 3)
    hist = np.bincount((q[..., 0] * 16 + q[..., 1] * 4 + q[..., 2]).ravel(), minlength=64) / q[..., 0].size
    gray = crop.mean(axis=2)
    energy = [np.abs(np.diff(gray[::s, ::s], axis=a)).mean() for s in (1, 2, 4) for a in (0, 1)]
    return np.concatenate([hist, crop.mean((0, 1)), crop.std((0, 1)), energy])


def render_crops(
    seeds: list[int],
    per_class: int,
    names: list[str] | None = None,
    progress=None,
    image_size: tuple[int, int] = (424, 240),
    looks: str = "plain",
):
    """Front-camera features at ``per_class`` positions per class, for each terrain seed,
    under ``looks``."""
    from semloco.envs import make_terrain_env

    names = names or list(load_catalogue())
    trail = class_trail(names)
    X, y = [], []
    for seed in seeds:
        env = make_terrain_env(trail=trail, terrain_seed=seed, image_size=image_size, looks=looks)
        rng = np.random.default_rng(seed)
        try:
            for ci, _name in enumerate(names):
                for _ in range(per_class):
                    # the crop looks ~0.7 m ahead: keep it inside this class's stretch
                    x = ci * STRETCH_M + rng.uniform(0.6, STRETCH_M - 1.6)
                    y_m = rng.uniform(-0.5, 0.5)
                    _stand_at(env, x, y_m, rng.uniform(-0.2, 0.2))
                    X.append(crop_features(_delivered_frame(env)))
                    y.append(ci)
                if progress:
                    progress(seed, _name)
        finally:
            env.close()
    return np.array(X), np.array(y)


CONTACT_SHEET_LOOKS = (
    ("plain", 1), ("train", 1), ("train", 2), ("train", 3), ("heldout", 2_000_000_001),
    ("heldout", 2_000_000_002), ("heldout", 2_000_000_003),
)  # fmt: skip
"""The contact sheet's columns: (range of looks, terrain seed); training looks on
demonstration seeds, held-out looks on evaluation seeds, as they are used."""


SEAM_VIEW_M = 0.9
"""How far before a seam the robot stands for a transition's frame (its crop spans the seam)."""


def contact_sheet_frames(
    columns=CONTACT_SHEET_LOOKS,
    names: list[str] | None = None,
    image_size: tuple[int, int] = (424, 240),
    seams: int = 3,
) -> tuple[dict[str, list[np.ndarray]], list[str]]:
    """The front camera's delivered frame of every class under each column's look (the robot
    standing 2.5 m into the class's stretch), then of the first ``seams`` transitions between
    consecutive classes (standing `SEAM_VIEW_M` before the seam: ``"a → b"`` rows); the frames
    per row and the column titles."""
    from semloco.envs import make_terrain_env

    names = names or list(load_catalogue())
    trail = class_trail(names)
    views = {n: ci * STRETCH_M + 2.5 for ci, n in enumerate(names)}
    for ci in range(1, min(seams, len(names) - 1) + 1):
        views[f"{names[ci - 1]} → {names[ci]}"] = ci * STRETCH_M - SEAM_VIEW_M
    frames: dict[str, list[np.ndarray]] = {row: [] for row in views}
    titles = []
    for looks, seed in columns:
        env = make_terrain_env(trail=trail, terrain_seed=seed, image_size=image_size, looks=looks)
        try:
            for row, x_m in views.items():
                _stand_at(env, x_m, 0.0, 0.0)
                frames[row].append(_delivered_frame(env))
        finally:
            env.close()
        titles.append(f"{looks} (seed {seed})" if looks == "plain" else f"{looks}, seed {seed}")
    return frames, titles


def _stand_at(env, x_m: float, y_m: float, yaw_rad: float) -> None:
    """The robot standing at (x, y) with ``yaw_rad``, on the trail's ground at x, the world's
    tiles laid around it."""
    from semloco.robot.a1 import PLACE_HEIGHT_M

    z_m = float(env.world.ground_height(np.array([x_m]), np.zeros(1))[0]) + PLACE_HEIGHT_M
    env.world.reset(x_m, 0.0)
    env.robot.reset(base_pos_m=(x_m, y_m, z_m), base_quat_wxyz=_yaw_quat(yaw_rad))


def _delivered_frame(env) -> np.ndarray:
    """The frame the camera delivers of the view it stands at (its exposure settled on it)."""
    raw = env.camera.read().rgb
    imaging = env.backend.imaging
    return raw if imaging is None else imaging.still(raw)


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2)))


def train_softmax(
    X: np.ndarray, y: np.ndarray, classes: int, epochs: int = 400, lr: float = 0.5, seed: int = 0
):
    """Multinomial logistic regression on standardised features (full-batch gradient descent)."""
    mean, std = X.mean(0), X.std(0) + 1e-6
    Z = (X - mean) / std
    rng = np.random.default_rng(seed)
    W = rng.normal(0, 0.01, (Z.shape[1], classes))
    b = np.zeros(classes)
    onehot = np.eye(classes)[y]
    for _ in range(epochs):
        logits = Z @ W + b
        p = np.exp(logits - logits.max(1, keepdims=True))
        p /= p.sum(1, keepdims=True)
        grad = (p - onehot) / len(Z)
        W -= lr * (Z.T @ grad + 1e-3 * W)
        b -= lr * grad.sum(0)

    def predict(Xn: np.ndarray) -> np.ndarray:
        return np.argmax(((Xn - mean) / std) @ W + b, axis=1)

    return predict


def run_looks(
    renders_per_class: int = 200,
    train_seeds: int = 4,
    test_seeds: int = 2,
    progress=None,
    image_size: tuple[int, int] = (424, 240),
    looks: str = "plain",
) -> dict:
    """Train on ``train_seeds`` terrain seeds, test on ``test_seeds`` others; returns accuracy.

    ``looks``: ``"plain"`` trains and tests on the plain look; ``"train"`` on the training
    range; ``"heldout"`` trains on the training range and tests on both (``accuracy`` is the
    held-out one, ``accuracy_by_looks`` has both).
    """
    from semloco.envs.looks import check_looks

    check_looks(looks)
    names = list(load_catalogue())
    started = time.perf_counter()
    per_seed = max(1, renders_per_class // (train_seeds + test_seeds))
    trained_on = "plain" if looks == "plain" else "train"
    tested_on = [trained_on] if looks != "heldout" else ["train", "heldout"]
    Xtr, ytr = render_crops(list(range(train_seeds)), per_seed, names, progress, image_size, trained_on)
    predict = train_softmax(Xtr, ytr, len(names))
    test_seed_list = list(range(100, 100 + test_seeds))
    scores = {}
    for test_looks in tested_on:
        Xte, yte = render_crops(test_seed_list, per_seed, names, progress, image_size, test_looks)
        scores[test_looks] = _scores(names, yte, predict(Xte))
    main = scores[tested_on[-1]]
    return {
        "classes": names,
        "looks": looks,
        "trained_on_looks": trained_on,
        "renders_per_class": per_seed * (train_seeds + test_seeds),
        "train_renders": len(ytr),
        "test_renders": len(yte),
        **main,
        "accuracy_by_looks": {k: v["accuracy"] for k, v in scores.items()},
        "per_class_accuracy_by_looks": {k: v["per_class_accuracy"] for k, v in scores.items()},
        "wall_s": time.perf_counter() - started,
    }


def _scores(names: list[str], truth: np.ndarray, pred: np.ndarray) -> dict:
    confusion = np.zeros((len(names), len(names)), int)
    np.add.at(confusion, (truth, pred), 1)
    return {
        "accuracy": float((pred == truth).mean()),
        "per_class_accuracy": {
            n: float(confusion[i, i] / max(confusion[i].sum(), 1)) for i, n in enumerate(names)
        },
        "confusion": confusion.tolist(),
    }
