"""Shared checkpoints are safe to load: plain data only; a pickled payload is refused unrun."""

import dataclasses
import pathlib

import numpy as np
import pytest
import torch

from semloco.cli import main
from semloco.perception.checkpoint import (
    CheckpointError,
    check_plain,
    convert_checkpoint,
    load_checkpoint,
    save_checkpoint,
)


class _Planted:
    """Unpickling this runs ``Path.touch(marker)``: what a crafted file could do instead."""

    def __init__(self, marker: pathlib.Path):
        self.marker = marker

    def __reduce__(self):
        return (pathlib.Path.touch, (self.marker,))


def test_a_checkpoint_carrying_a_pickled_payload_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "ran"
    bad = tmp_path / "crafted.pt"
    torch.save({"kind": "speed-policy", "version": 1, "head": _Planted(marker)}, bad)
    with pytest.raises(CheckpointError, match=r"needs pickle to load.*semloco checkpoint convert"):
        load_checkpoint(bad, "speed-policy")
    assert not marker.exists()  # nothing in the file ran


def test_a_checkpoint_saves_and_loads_as_plain_data(tmp_path):
    payload = {"head": {"w": torch.ones(3)}, "image_size": (64, 48), "history": [{"loss": 0.5}], "note": None}
    path = save_checkpoint(tmp_path / "p.pt", "speed-policy", payload)
    data = load_checkpoint(path, "speed-policy")
    assert data["image_size"] == (64, 48) and data["history"] == [{"loss": 0.5}]
    assert torch.equal(data["head"]["w"], torch.ones(3))


def test_a_payload_that_would_need_pickle_is_refused_at_save_naming_the_entry(tmp_path):
    with pytest.raises(ValueError, match=r"payload\['config'\]\['mean'\] is a numpy.ndarray"):
        save_checkpoint(tmp_path / "p.pt", "speed-policy", {"config": {"mean": np.zeros(3)}})
    assert not (tmp_path / "p.pt").exists()
    check_plain({"a": [1, 2.0, "x", torch.zeros(1)], 3: (None, True)})  # plain: no error


@dataclasses.dataclass(frozen=True)
class _OldConfig:
    epochs: int
    scale: np.ndarray


def test_an_older_pickled_checkpoint_converts_once_when_trusted_and_then_loads_safely(tmp_path, capsys):
    old = tmp_path / "old.pt"
    torch.save({"kind": "speed-policy", "version": 1, "config": _OldConfig(3, np.array([0.5, 2.0])),
                "mean": np.float32(0.25), "head": {"w": torch.arange(3.0)}}, old)  # fmt: skip
    with pytest.raises(CheckpointError, match="needs pickle"):
        load_checkpoint(old, "speed-policy")
    with pytest.raises(CheckpointError, match="trust"):
        convert_checkpoint(old, tmp_path / "new.pt")
    assert main(["checkpoint", "convert", str(old), str(tmp_path / "new.pt")]) == 2  # --trust required
    assert "trust" in capsys.readouterr().err
    assert main(["checkpoint", "convert", str(old), str(tmp_path / "new.pt"), "--trust"]) == 0
    data = load_checkpoint(tmp_path / "new.pt", "speed-policy")
    assert data["config"]["epochs"] == 3 and torch.equal(data["config"]["scale"], torch.tensor([0.5, 2.0]))
    assert data["mean"] == pytest.approx(0.25) and torch.equal(data["head"]["w"], torch.arange(3.0))


def test_the_shipped_segmentation_checkpoint_loads_without_pickle():
    from semloco.resources import default_segmentation_checkpoint

    data = load_checkpoint(default_segmentation_checkpoint(), "segmentation")
    assert data["kind"] == "segmentation" and "state_dict" in data
