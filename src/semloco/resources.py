"""Locate the data that ships with semloco: the A1 model, environment and training recipes.

In a wheel, the repository's top-level ``assets/``, ``envs/`` and ``train/`` folders are
installed as ``semloco/_data/...``; in a source checkout (editable install) they are read
from the repository root. Both are resolved here, once, so no other module guesses paths.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_TOP_LEVEL = ("assets", "envs", "train")


def data_path(kind: str) -> Path:
    """Return the folder holding one kind of shipped data.

    Parameters
    ----------
    kind : {"assets", "envs", "train"}
        Which top-level data folder.

    Raises
    ------
    ValueError
        For an unknown kind.
    FileNotFoundError
        When the folder is neither installed nor in a source checkout.
    """
    if kind not in _TOP_LEVEL:
        raise ValueError(f"unknown data kind {kind!r}; expected one of {_TOP_LEVEL}")
    installed = Path(str(resources.files("semloco"))) / "_data" / kind
    if installed.is_dir():
        return installed
    checkout = Path(__file__).resolve().parents[2] / kind
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError(
        f"semloco data folder {kind!r} not found (looked in {installed} and {checkout}); reinstall semloco"
    )


def a1_model_path() -> Path:
    """Path of the A1 MJCF that ships with semloco (``assets/a1/a1.xml``)."""
    return data_path("assets") / "a1" / "a1.xml"


SEGMENTATION_CHECKPOINTS = {
    "plain": "fchardnet70_offroad_sim.pt",
    "train": "fchardnet70_offroad_sim_looks.pt",
}
"""The shipped segmentation checkpoint for demonstrations of each range of looks: pre-trained on
the simulated off-road dataset under its plain look, or over the training range of looks."""


def default_segmentation_checkpoint(looks: str = "plain") -> Path:
    """Path of the small pre-trained FCHarDNet-70 segmentation checkpoint that ships with semloco
    for demonstrations recorded under ``looks`` (`SEGMENTATION_CHECKPOINTS`).

    The default ``--segmentation`` of ``semloco train`` and ``semloco bench ablation``, which
    pass the training folder's looks (``assets/weights/``; see ``assets/weights/README.md``).

    Raises
    ------
    ValueError
        ``looks`` names no shipped checkpoint (``"heldout"``: nothing trains on held-out looks).
    """
    if looks not in SEGMENTATION_CHECKPOINTS:
        raise ValueError(
            f"no segmentation checkpoint ships for looks {looks!r} "
            f"(known: {sorted(SEGMENTATION_CHECKPOINTS)}); held-out looks are for evaluation only"
        )
    return data_path("assets") / "weights" / SEGMENTATION_CHECKPOINTS[looks]
