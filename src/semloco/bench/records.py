"""`JsonRecord`: frozen dataclasses that read and write themselves as JSON, by their fields.

The base of every stored benchmark record (`semloco.bench.results`,
`semloco.bench.field_results`): ``to_json()`` gives a JSON-able dict in field order, and
``from_json()`` reads it back, also from files written by earlier versions (a field with a
default may be missing; keys no field knows are ignored).
"""

from __future__ import annotations

import functools
import types
import typing
from dataclasses import MISSING, fields
from typing import Any, TypeVar

R = TypeVar("R", bound="JsonRecord")

OMIT_NONE = "omit_none"  # field metadata: leave the key out of to_json() while the value is None


class JsonRecord:
    """Base of the records: `to_json` / `from_json` derived from the dataclass fields.

    Values are written as they are, except nested records (their own ``to_json``) and tuples
    (JSON lists); reading turns lists back into tuples and nested dicts back into records,
    as the field's type hint says.
    """

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict of the fields, in field order."""
        out = {}
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if value is None and f.metadata.get(OMIT_NONE):
                continue
            out[f.name] = _encode(value)
        return out

    @classmethod
    def from_json(cls: type[R], data: dict[str, Any]) -> R:
        """Read a record written by `to_json` (or by an earlier version, see the module)."""
        if not isinstance(data, dict):
            raise ValueError(f"{cls.__name__}: expected a JSON object, got {type(data).__name__}")
        hints = _hints(cls)
        kwargs = {}
        for f in fields(cls):  # type: ignore[arg-type]
            if f.name in data:
                kwargs[f.name] = _decode(hints[f.name], data[f.name])
            elif f.default is MISSING and f.default_factory is MISSING:
                raise ValueError(f"{cls.__name__} record has no {f.name!r} (keys: {sorted(data)})")
        return cls(**kwargs)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _encode(value: Any) -> Any:
    if hasattr(value, "to_json"):
        return value.to_json()
    if isinstance(value, tuple | list):
        return [_encode(v) for v in value]
    if isinstance(value, dict):
        return {k: _encode(v) for k, v in value.items()}
    return value


def _decode(hint: Any, value: Any) -> Any:
    if value is None:
        return None
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return _decode(args[0], value) if len(args) == 1 else value  # a union of scalars
    if origin is tuple:
        return tuple(_decode(typing.get_args(hint)[0], v) for v in value)
    if origin is dict:
        return {k: _decode(typing.get_args(hint)[1], v) for k, v in value.items()}
    if isinstance(hint, type) and hasattr(hint, "from_json"):
        return hint.from_json(value)
    return value


def check_failure_count(record: Any) -> None:
    """Refuse a record whose ``failures`` count differs from its ``failure_log``."""
    if record.failures != len(record.failure_log):
        raise ValueError(
            f"{type(record).__name__}: failures = {record.failures} but the log holds "
            f"{len(record.failure_log)} failures"
        )
