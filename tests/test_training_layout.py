"""The training wing's layout: old import paths warn and still work; demos need no perception."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    ("name", "home"),
    [
        ("TrainConfig", "semloco.training.bc"),
        ("cache_region_features", "semloco.training.features"),
        ("r_squared", "semloco.training.evaluation"),
        ("segment_r2", "semloco.training.evaluation"),
    ],
)
def test_old_perception_bc_names_warn_and_are_the_moved_objects(name, home):
    import importlib

    from semloco.perception import bc

    with pytest.warns(DeprecationWarning, match=home):
        old = getattr(bc, name)
    assert old is getattr(importlib.import_module(home), name)


def test_old_closed_loop_r2_warns_and_still_returns_a_plain_dict(monkeypatch):
    from semloco.bench import policy_eval
    from semloco.bench.results import ClosedLoopResult
    from semloco.perception import bc
    from semloco.sim.failures import Failure

    record = ClosedLoopResult(
        trail="grass",
        r2=0.5,
        failures=1,
        failure_log=(Failure(kind="fall", reason="trunk tipped over", x_m=3.0),),
        time_s=12.0,
        segments=(),
    )
    monkeypatch.setattr(policy_eval, "closed_loop_r2", lambda *a, **kw: record)
    with pytest.warns(DeprecationWarning, match="semloco.bench.policy_eval"):
        old = bc.closed_loop_r2
    assert old("policy", "demos") == {
        "trail": "grass",
        "r2": 0.5,
        "failures": 1,
        "failure_log": [{"kind": "fall", "reason": "trunk tipped over", "x_m": 3.0}],
        "time_s": 12.0,
        "segments": [],
    }


def test_old_train_speed_policy_warns_and_keeps_its_positional_parameters(monkeypatch):
    from semloco.perception import bc
    from semloco.training import bc as training_bc

    calls = []
    monkeypatch.setattr(training_bc, "train_speed_policy", lambda *a, **kw: calls.append((a, kw)) or {})
    with pytest.warns(DeprecationWarning, match="semloco.training.bc"):
        old = bc.train_speed_policy
    old("demos", "out.pt", None, "val", "seg.pt", "cpu", True, False)
    assert calls == [
        (
            ("demos", "out.pt", None),
            {
                "val_demos": "val",
                "segmentation": "seg.pt",
                "device": "cpu",
                "resume": True,
                "progress": False,
                "cache_dir": None,
                "tensorboard_dir": None,
            },
        )
    ]


def test_train_speed_policy_takes_its_options_by_keyword_only():
    from semloco.training.bc import train_speed_policy

    with pytest.raises(TypeError, match="positional"):
        train_speed_policy("demos", "out.pt", None, "val")


def test_old_segmentation_pretrain_names_warn_and_are_the_moved_objects():
    from semloco.segmentation import pretrain as old
    from semloco.training import pretrain_segmentation as new

    for name in ("PretrainConfig", "pretrain", "export_segmentation", "load_recipe", "load_segmentation"):
        with pytest.warns(DeprecationWarning, match="semloco.training.pretrain_segmentation"):
            assert getattr(old, name) is getattr(new, name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        old.nothing  # noqa: B018


def test_speed_clip_lives_beside_the_skill_and_the_old_path_warns():
    from semloco.control.gait import SPEED_CLIP_MPS
    from semloco.perception import speed_head

    assert SPEED_CLIP_MPS == (0.5, 2.0)
    with pytest.warns(DeprecationWarning, match="semloco.control.gait"):
        assert speed_head.SPEED_CLIP_MPS is SPEED_CLIP_MPS


def test_importing_the_demos_loads_no_perception():
    code = (
        "import sys, semloco.demos, semloco.demos.collect, semloco.demos.teleop; "
        "print(sorted(m for m in sys.modules if m.startswith(('semloco.perception', 'torch'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
