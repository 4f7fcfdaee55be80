"""``semloco bench looks``: does a terrain class's look predict the class?

Renders the front camera over every class (a trail with one stretch per class, built with a
given terrain seed), cuts the crop the speed policy looks at (the bottom trapezoid's bounding
box, ≈ 0.5–0.9 m ahead), and trains a small softmax classifier on colour-histogram and
texture-energy features from renders with some seeds; accuracy is measured on renders with
*other* seeds (other bumps, texture instances and tints).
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
):
    """Front-camera features at ``per_class`` positions per class, for each terrain seed."""
    from semloco.envs import make_terrain_env
    from semloco.robot.a1 import PLACE_HEIGHT_M

    names = names or list(load_catalogue())
    trail = class_trail(names)
    X, y = [], []
    for seed in seeds:
        env = make_terrain_env(trail=trail, terrain_seed=seed, image_size=image_size)
        rng = np.random.default_rng(seed)
        try:
            for ci, _name in enumerate(names):
                for _ in range(per_class):
                    # the crop looks ~0.7 m ahead: keep it inside this class's stretch
                    x = ci * STRETCH_M + rng.uniform(0.6, STRETCH_M - 1.6)
                    env.world.reset(x, 0.0)
                    env.robot.reset(
                        base_pos_m=(
                            x,
                            rng.uniform(-0.5, 0.5),
                            float(env.world.ground_height(np.array([x]), np.zeros(1))[0]) + PLACE_HEIGHT_M,
                        ),
                        base_quat_wxyz=_yaw_quat(rng.uniform(-0.2, 0.2)),
                    )
                    X.append(crop_features(env.camera.read().rgb))
                    y.append(ci)
                if progress:
                    progress(seed, _name)
        finally:
            env.close()
    return np.array(X), np.array(y)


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
) -> dict:
    """Train on ``train_seeds`` terrain seeds, test on ``test_seeds`` others; returns accuracy."""
    names = list(load_catalogue())
    started = time.perf_counter()
    per_seed = max(1, renders_per_class // (train_seeds + test_seeds))
    Xtr, ytr = render_crops(list(range(train_seeds)), per_seed, names, progress, image_size)
    Xte, yte = render_crops(list(range(100, 100 + test_seeds)), per_seed, names, progress, image_size)
    predict = train_softmax(Xtr, ytr, len(names))
    pred = predict(Xte)
    confusion = np.zeros((len(names), len(names)), int)
    np.add.at(confusion, (yte, pred), 1)
    return {
        "classes": names,
        "renders_per_class": per_seed * (train_seeds + test_seeds),
        "train_renders": len(ytr),
        "test_renders": len(yte),
        "accuracy": float((pred == yte).mean()),
        "per_class_accuracy": {
            n: float(confusion[i, i] / max(confusion[i].sum(), 1)) for i, n in enumerate(names)
        },
        "confusion": confusion.tolist(),
        "wall_s": time.perf_counter() - started,
    }
