"""Configs as data: build (nested, frozen) config dataclasses from TOML tables."""

from __future__ import annotations

import dataclasses
import tomllib
import typing
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")


def from_mapping(cls: type[T], values: dict[str, Any], where: str = "") -> T:
    """Instantiate dataclass ``cls`` from a mapping, recursing into nested dataclass fields.

    Keys not named are left at their defaults; an unknown key raises `ValueError` naming it
    with its dotted path, so a typo never silently keeps a default.
    """
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"unknown {cls.__name__} key(s) {[where + k for k in unknown]}")
    kwargs = {}
    for name, value in values.items():
        kind = hints[name]
        if dataclasses.is_dataclass(kind) and isinstance(value, dict):
            kwargs[name] = from_mapping(kind, value, f"{where}{name}.")
        else:
            kwargs[name] = value
    return cls(**kwargs)


def load_toml(cls: type[T], path: Path | str, table: str | None = None) -> T:
    """Read ``cls`` from a TOML file (optionally from one of its tables)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"cannot read {cls.__name__} from {path}: {err}") from err
    if table is not None:
        if table not in data:
            raise ValueError(f"{path} has no [{table}] table")
        data = data[table]
    return from_mapping(cls, data)
