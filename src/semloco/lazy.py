"""Package attributes that import their module on first use.

`semloco.robot` and `semloco.envs` export MuJoCo-backed classes beside light types; loading
those on first use keeps ``import semloco.control`` (which needs only the types) free of MuJoCo.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_attributes(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A module ``__getattr__`` and ``__dir__`` for ``package`` that load ``homes`` lazily.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    homes : mapping of str to str
        Attribute name -> the module that defines it.

    Returns
    -------
    (__getattr__, __dir__)
        To assign at the package's module level; a name is resolved once, then cached in the
        package's namespace.
    """

    def __getattr__(name: str) -> Any:  # noqa: N807  (the module hook's name)
        if name not in homes:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(homes[name]), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(set(vars(sys.modules[package])) | set(homes))

    return __getattr__, __dir__
