"""Argument types shared by the ``semloco`` commands.

Each parser turns one command-line string into a checked value, or raises
`argparse.ArgumentTypeError` with a message naming the option and the bad text, so argparse
prints it as a usage error (exit status 2) before any work starts.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def positive_int(name: str) -> Callable[[str], int]:
    """Return a parser of integers ≥ 1 for the option ``name``.

    Parameters
    ----------
    name : str
        The option as the user typed it (``"--workers"``), used in error messages.
    """

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be ≥ 1, got {v}")
        return v

    return parse


def finite(kind: str) -> Callable[[str], float]:
    """Return a parser of finite floats (no ``nan`` or ``inf``) for the option ``kind``.

    Parameters
    ----------
    kind : str
        The option as the user typed it (``"--speed"``), used in error messages.
    """

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        return value

    return parse


def positive_float(name: str) -> Callable[[str], float]:
    """Return a parser of finite floats > 0 for the option ``name``.

    Parameters
    ----------
    name : str
        The option as the user typed it (``"--lr"``), used in error messages.
    """
    parse_finite = finite(name)

    def parse(text: str) -> float:
        v = parse_finite(text)
        if not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be a positive finite number, got {text!r}")
        return v

    return parse


def image_size(text: str) -> tuple[int, int]:
    """Parse ``WxH`` (e.g. ``424x240``) into ``(width_px, height_px)``, within 16x16 … 1280x960."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"image size must look like 424x240, got {text!r}") from None
    if not (16 <= w <= 1280 and 16 <= h <= 960):
        raise argparse.ArgumentTypeError(f"image size {w}x{h} outside 16x16 … 1280x960")
    return w, h


def policy_list(text: str) -> list[str]:
    """``--policies``: comma-separated specs, at least one."""
    policies = [p.strip() for p in text.split(",") if p.strip()]
    if not policies:
        raise ValueError("--policies is empty")
    return policies


def add_profile_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--profile {a1,ideal}``: which simulated A1 walks (`semloco.robot.profiles`)."""
    from semloco.robot.profiles import DEFAULT_PROFILE, PROFILE_NAMES

    parser.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        default=DEFAULT_PROFILE,
        help="simulated robot: 'a1' (the real one's motor limits, sensor noise, latency, IMU drift) "
        "or 'ideal' (exact sensing, a plain torque clip)",
    )


def add_looks_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--looks {plain,train,heldout}``: the camera's range of looks (`semloco.envs.looks`)."""
    from semloco.envs.looks import LOOKS

    parser.add_argument(
        "--looks",
        choices=LOOKS,
        default="plain",
        help="how the world looks to the camera: 'plain' (one light, no shadows, no camera "
        "effects), 'train' or 'heldout' (drawn per terrain seed from that range of "
        "envs/appearance.toml: sun, sky, haze, shadows, texture moods, exposure, blur, noise, JPEG)",
    )


def looks_list(text: str) -> tuple[str, ...]:
    """Parse a comma-separated list of ranges of looks (`semloco.envs.looks.LOOKS`)."""
    from semloco.envs.looks import LOOKS

    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in LOOKS]
    if not names or bad:
        raise argparse.ArgumentTypeError(f"--looks takes some of {', '.join(LOOKS)}, got {text!r}")
    return names


def add_controller_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--controller TOML``: the controller's settings as data (`controller_from_toml`)."""
    from pathlib import Path

    parser.add_argument(
        "--controller",
        type=Path,
        default=None,
        metavar="TOML",
        help="controller settings: a [controller] table of `ControllerConfig` fields, a table per "
        "nested one (see train/controller_gains.toml); default: the library's",
    )


def controller_from_toml(path):
    """The `ControllerConfig` of a ``--controller`` file's ``[controller]`` table (keys left out
    keep their defaults; an unknown key is refused by its dotted name); None for no file."""
    if path is None:
        return None
    from semloco.config import load_toml
    from semloco.control import ControllerConfig

    return load_toml(ControllerConfig, path, table="controller")
