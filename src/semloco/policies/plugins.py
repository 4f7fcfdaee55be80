"""A user's own policy by spec: ``module.path:factory[?key=value&key=value…]``.

Every benchmark takes a policy spec; this resolver (added to `REGISTRY` after the built-in
names) lets the spec name a factory in the user's own package instead:

    semloco bench trail --policies fixed-slow,mylab.policies:make_policy?speed_mps=0.9

The factory is imported from ``module.path`` (which must be importable where the runs run:
installed, or on ``PYTHONPATH``) and called with the ``key=value`` pairs as keyword
arguments, each value read as JSON where it parses as JSON (``0.9``, ``true``, ``"x"``,
``[1, 2]``) and as a string otherwise, and with ``seed=`` when the factory takes a ``seed``.
It returns an object of the policy protocol (`semloco.policies.protocol`), which the
benchmarks wrap in a `UserPolicy`. A spec naming a module that does not import or a factory the
module lacks is refused by name when the spec is resolved, before any walking.

Whether the policy is privileged (reads the simulator's ground truth) is the factory's own
declaration, its ``privileged`` attribute (a class's class attribute, or one set on a
function), so a spec's `PolicyInfo` says it without building the policy.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import json
import re
from pathlib import Path
from typing import Any
from urllib.parse import parse_qsl

from semloco.policies.registry import PolicyArgument, PolicyKind, PolicyRequest

PLUGIN_USAGE = "module.path:factory[?key=value&…]"
"""How a plug-in spec is written (listed beside the built-in names)."""

_SPEC = re.compile(
    r"^(?P<module>[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*):(?P<factory>[A-Za-z_]\w*)(?:\?(?P<query>.*))?$"
)
_ARGUMENT = PolicyArgument("FACTORY", "the factory's name in the module")


def parse_plugin_spec(spec: str) -> tuple[str, str, dict[str, Any]] | None:
    """``(module, factory, keyword arguments)`` of a plug-in spec; None for a spec of another
    form.

    Raises
    ------
    ValueError
        A query that is not ``key=value`` pairs, or a key given twice.
    """
    match = _SPEC.match(spec)
    if match is None:
        return None
    query = match["query"]
    kwargs: dict[str, Any] = {}
    if query:
        try:
            pairs = parse_qsl(query, keep_blank_values=True, strict_parsing=True)
        except ValueError:
            raise ValueError(f"policy {spec!r}: after '?' give key=value pairs joined by '&'") from None
        for key, text in pairs:
            if not key.isidentifier() or key in kwargs:
                raise ValueError(f"policy {spec!r}: {key!r} is not a keyword or is given twice")
            kwargs[key] = _value(text)
    return match["module"], match["factory"], kwargs


def _value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def load_factory(spec: str, module_name: str, factory_name: str) -> Any:
    """The callable ``factory_name`` of ``module_name``; `ValueError` naming what is missing."""
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ValueError(f"policy {spec!r}: module {module_name!r} cannot be imported ({err})") from None
    factory = getattr(module, factory_name, None)
    if factory is None:
        raise ValueError(f"policy {spec!r}: module {module_name!r} has no {factory_name!r}")
    if not callable(factory):
        raise ValueError(f"policy {spec!r}: {module_name}.{factory_name} is not callable")
    return factory


def build_plugin(spec: str, seed: int = 0, device: str = "cpu") -> Any:
    """Call the factory a plug-in spec names (with ``seed`` and ``device`` where it takes them);
    the object it returns, as it returns it."""
    parsed = parse_plugin_spec(spec)
    if parsed is None:
        raise ValueError(f"policy {spec!r} is not of the form {PLUGIN_USAGE}")
    module_name, factory_name, kwargs = parsed
    factory = load_factory(spec, module_name, factory_name)
    try:
        accepted = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        accepted = {}
    for name, value in (("seed", seed), ("device", device)):
        if name in accepted and name not in kwargs:
            kwargs[name] = value
    try:
        return factory(**kwargs)
    except TypeError as err:
        call = f"{module_name}.{factory_name}({_shown(kwargs)})"
        raise ValueError(f"policy {spec!r}: {call} failed: {err}") from None


def _shown(kwargs: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in kwargs.items())


def resolve_plugin(spec: str) -> tuple[PolicyKind, str | None] | None:
    """The resolver `PolicyRegistry.add_resolver` takes for plug-in specs (asked after the
    registered names, so ``fixed:1.2`` stays the built-in kind's): it names a spec of the
    plug-in form and checks that its factory exists (its module is imported to look)."""
    parsed = parse_plugin_spec(spec)
    if parsed is None:
        return None
    module_name, factory_name, _ = parsed
    factory = load_factory(spec, module_name, factory_name)
    kind = PolicyKind(
        module_name,
        _build_user_policy,
        f"the user's policy {module_name}.{factory_name}",
        argument=_ARGUMENT,
        privileged=bool(getattr(factory, "privileged", False)),
        digest_of=plugin_digest,
    )
    return kind, spec.partition(":")[2]


def plugin_digest(spec: str) -> str:
    """16 hex digits of the SHA-256 of what a plug-in spec's policy is made of: its module's
    source file and every file a ``key=value`` names (weights, say). A stored run is keyed by
    it, so an edited module or new weights under the same name walk the run again."""
    parsed = parse_plugin_spec(spec)
    if parsed is None:
        return ""
    module_name, _, kwargs = parsed
    digest = hashlib.sha256()
    source = getattr(importlib.import_module(module_name), "__file__", None)
    for path in [source, *(v for v in kwargs.values() if isinstance(v, str))]:
        if path and Path(path).is_file():
            digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:16]


def _build_user_policy(request: PolicyRequest) -> Any:
    from semloco.policies.protocol import UserPolicy

    return UserPolicy(build_plugin(request.spec, request.seed, request.device), request.spec)
