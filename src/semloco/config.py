"""Configs as data: build (nested, frozen) config dataclasses from TOML tables, and digest them.

`from_mapping` and `load_toml` read a config; `settings_digest` names one by a short stable
hash, for keys that must change whenever a setting does (a benchmark's stored runs).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tomllib
import typing
from enum import Enum
from pathlib import Path, PurePath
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


KEYED_OFF_DEFAULT = "keyed_off_default"
"""Metadata flag of a settings field that digests and stored keys hold only when it differs from
the field's default: a setting added after results were stored (at a default that changes
nothing) leaves their digests as they were, so they are still found."""

KEYED_OFF = "keyed_off"
"""Metadata key of a settings field whose value is the one digests leave out: the setting's
value before it was added (``field(default=0.5, metadata={KEYED_OFF: math.inf})``). Unlike
`KEYED_OFF_DEFAULT`, the default may then change: results stored at the old value keep their
digests, and those at the new default are keyed by it, so neither is taken for the other."""


def unkeyed(f: dataclasses.Field, value: Any) -> bool:
    """Whether field ``f`` holding ``value`` is left out of digests and stored keys
    (`KEYED_OFF`, `KEYED_OFF_DEFAULT`)."""
    if KEYED_OFF in f.metadata:
        return value == f.metadata[KEYED_OFF]
    return bool(f.metadata.get(KEYED_OFF_DEFAULT)) and value == f.default


def settings_digest(settings: Any) -> str:
    """A stable digest of a settings dataclass: 16 hex digits of the SHA-256 of its fields.

    The fields are read recursively (nested dataclasses, tuples, lists, sets, dicts, enums,
    paths, numpy arrays and scalars) into one canonical text: dict keys sorted, floats written
    exactly, each dataclass with its class name; a field marked `KEYED_OFF_DEFAULT` only where
    it is off its default, one marked `KEYED_OFF` only where it is off that value. Equal
    settings give the same digest in every process and Python session; no object id, memory
    address or insertion order enters it.

    Parameters
    ----------
    settings : a dataclass instance (e.g. `semloco.control.ControllerConfig`).

    Raises
    ------
    TypeError
        ``settings`` is no dataclass instance, or a field holds a value with no stable text
        (a function, an arbitrary object); the message names the field.
    """
    if not dataclasses.is_dataclass(settings) or isinstance(settings, type):
        raise TypeError(f"settings_digest needs a dataclass instance, got {type(settings).__name__}")
    text = json.dumps(_canonical(settings, type(settings).__name__), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _canonical(value: Any, where: str) -> Any:
    """``value`` as JSON data that depends only on its contents (see `settings_digest`)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        names = [f.name for f in dataclasses.fields(value) if not unkeyed(f, getattr(value, f.name))]
        fields = {name: _canonical(getattr(value, name), f"{where}.{name}") for name in names}
        return {"__class__": type(value).__qualname__, **fields}
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, Enum):
        return _canonical(value.value, where)
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, tuple | list):
        return [_canonical(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, set | frozenset):
        items = [_canonical(v, f"{where}{{}}") for v in value]
        return sorted(items, key=lambda v: json.dumps(v, sort_keys=True))
    if isinstance(value, dict):
        return {str(k): _canonical(v, f"{where}[{k!r}]") for k, v in value.items()}
    if hasattr(value, "dtype") and hasattr(value, "tolist"):  # a numpy array or scalar
        if getattr(value, "ndim", 0) == 0:
            return _canonical(value.item(), where)
        return {"dtype": str(value.dtype), "shape": list(value.shape), "values": value.tolist()}
    raise TypeError(f"settings_digest: {where} holds a {type(value).__name__}, which has no stable text")
