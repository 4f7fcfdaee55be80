"""Settings digests: stable names for config dataclasses, for keys that follow every setting."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from semloco.config import KEYED_OFF, _canonical, settings_digest
from semloco.control import ControllerConfig, MpcConfig


@dataclasses.dataclass(frozen=True)
class Inner:
    gains: tuple[float, ...] = (1.0, 2.0)
    table: dict = dataclasses.field(default_factory=lambda: {"b": 2, "a": 1})


@dataclasses.dataclass(frozen=True)
class Outer:
    inner: Inner = dataclasses.field(default_factory=Inner)
    weights: np.ndarray = dataclasses.field(default_factory=lambda: np.array([0.5, 0.25]))
    name: str = "x"


def test_a_settings_digest_follows_every_nested_setting_and_nothing_else():
    base = settings_digest(Outer())
    assert base == settings_digest(Outer()) and len(base) == 16  # another object, the same settings
    assert settings_digest(Outer(Inner(table={"a": 1, "b": 2}))) == base  # dict order is no setting
    assert settings_digest(Outer(Inner(gains=(1.0, 2.5)))) != base
    assert settings_digest(Outer(Inner(table={"a": 1, "b": 3}))) != base
    assert settings_digest(Outer(weights=np.array([0.5, 0.26]))) != base
    assert settings_digest(Outer(weights=np.array([[0.5, 0.25]]))) != base  # another shape


def test_a_controller_digest_changes_with_the_mpc_horizon_and_is_the_same_in_another_process():
    default = settings_digest(ControllerConfig())
    shorter = ControllerConfig(mpc=dataclasses.replace(MpcConfig(), horizon_steps=5))
    assert settings_digest(shorter) != default
    code = "from semloco.config import settings_digest; from semloco.control import ControllerConfig; "
    code += "print(settings_digest(ControllerConfig()))"
    elsewhere = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert elsewhere.stdout.strip() == default


def test_settings_without_a_stable_text_are_refused_by_name():
    def callback() -> None:
        return None

    @dataclasses.dataclass(frozen=True)
    class WithHook:
        hook: object = callback

    with pytest.raises(TypeError, match=r"WithHook\.hook holds a function"):
        settings_digest(WithHook())
    with pytest.raises(TypeError, match="needs a dataclass instance"):
        settings_digest({"horizon": 10})


@dataclasses.dataclass(frozen=True)
class Added:
    gain: float = 1.0
    gate: float = dataclasses.field(default=0.5, metadata={KEYED_OFF: float("inf")})


def test_a_setting_keyed_off_its_former_value_keeps_old_digests_and_keys_its_new_default():
    off, on = float("inf"), 0.5
    texts = {gate: _canonical(Added(gate=gate), "Added") for gate in (off, on)}
    assert "gate" not in texts[off]  # the value stored results walked with: their keys stay
    assert texts[on]["gate"] == on  # the new default is keyed, so neither is taken for the other
    assert settings_digest(Added(gate=off)) != settings_digest(Added())
