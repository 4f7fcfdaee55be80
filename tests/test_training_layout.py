"""The training wing's layout: the moved names have one home each; demos need no perception."""

import importlib
import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    "module", ["semloco.cli_learn", "semloco.perception.bc", "semloco.segmentation.pretrain"]
)
def test_the_old_homes_of_moved_names_are_gone(module):
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module(module)


@pytest.mark.parametrize(
    ("module", "name"),
    [
        ("semloco.perception.speed_head", "SPEED_CLIP_MPS"),
        ("semloco.imageio", "encode_png"),
        ("semloco.imageio", "decode_png"),
    ],
)
def test_the_old_names_of_moved_objects_are_gone(module, name):
    assert not hasattr(importlib.import_module(module), name)


def test_train_speed_policy_takes_its_options_by_keyword_only():
    from semloco.training.bc import train_speed_policy

    with pytest.raises(TypeError, match="positional"):
        train_speed_policy("demos", "out.pt", None, "val")


def test_importing_the_demos_loads_no_perception():
    code = (
        "import sys, semloco.demos, semloco.demos.collect, semloco.demos.teleop; "
        "print(sorted(m for m in sys.modules if m.startswith(('semloco.perception', 'torch'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
