"""The policy registry: policy names, the factories that build them and what benchmarks need.

A policy *spec* is a string such as ``fixed-slow``, ``fixed:1.2`` or ``learned:/runs/p.pt``.
`PolicyRegistry.resolve` turns it into a registered `PolicyKind` and the argument after ``:``
by asking its resolvers in order; the first resolver matches the registered names, and further
ones (`PolicyRegistry.add_resolver`) can name policies some other way without any change here.
What a spec names is known without building the policy (`PolicyRegistry.info`: whether it is
privileged, its row of the paper's Table 1, its name in tables, the digest of the file it
reads); `PolicyRegistry.build` calls the kind's factory.

The built-in kinds are registered in `semloco.policies.builtin` on `REGISTRY`, which
`semloco.policies.make_policy` builds from.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class PolicyArgument:
    """What a kind takes after ``:`` in its spec.

    Attributes
    ----------
    placeholder : its name in usage texts (``CKPT`` in ``learned:CKPT``).
    what : what to give, for the error when it is missing (``"the checkpoint path"``).
    is_file : it names a file the policy reads: a stored run is keyed by the file's digest and
        tables show the file's name only (``learned:/long/path/policy.pt`` → ``learned:policy.pt``).
    optional : the kind is also named without it (``field-planner`` and
        ``field-planner:SWEEP_JSON``).
    """

    placeholder: str
    what: str
    is_file: bool = False
    optional: bool = False


@dataclass(frozen=True)
class PolicyRequest:
    """What a factory builds from: the spec, the kind's name, the argument after ``:`` (None
    without one), the seed of the policy's own draws and the torch device of its networks."""

    spec: str
    kind: str
    argument: str | None = None
    seed: int = 0
    device: str = "cpu"


PolicyFactory = Callable[[PolicyRequest], Any]
"""Builds a policy (a `semloco.policies.skills.SkillPolicy`; the registry sits below the policy
classes, which name their origin with its `PolicyInfo`)."""


@dataclass(frozen=True)
class PolicyInfo:
    """What a spec names, known without building the policy.

    Attributes
    ----------
    spec : the spec as written.
    kind : the kind's name (``"fully-adaptive"`` for ``fully-adaptive:CKPT``).
    argument : what came after ``:`` (None without it).
    privileged : the policy reads the simulator's ground truth, which a real robot lacks.
    paper_key : its row of the paper's Table 1 (``fully-adaptive`` → ``"learned"``); None for
        kinds the paper has no row for.
    argument_is_file : the argument names a file the policy reads (`PolicyArgument.is_file`).
    digest_of : what `checkpoint_digest` returns for the spec, for kinds whose policy is made
        of more than one file (a plug-in's module and the files its spec names); None: the
        argument's file.
    """

    spec: str
    kind: str
    argument: str | None = None
    privileged: bool = False
    paper_key: str | None = None
    argument_is_file: bool = False
    digest_of: Callable[[str], str] | None = field(default=None, compare=False, repr=False)

    @property
    def display_name(self) -> str:
        """The spec for tables: a file argument by its name (``learned:policy.pt``)."""
        if self.argument_is_file and self.argument:
            return f"{self.kind}:{Path(self.argument).name}"
        return self.spec

    def checkpoint_digest(self) -> str:
        """16 hex digits of the SHA-256 of the file the argument names (or `digest_of`'s);
        "" without one."""
        if self.digest_of is not None:
            return self.digest_of(self.spec)
        if self.argument_is_file and self.argument and Path(self.argument).is_file():
            return hashlib.sha256(Path(self.argument).read_bytes()).hexdigest()[:16]
        return ""


@dataclass(frozen=True)
class PolicyKind:
    """A registered kind of policy.

    Attributes
    ----------
    name : the spec's name (before any ``:``).
    factory : builds the policy from a `PolicyRequest`.
    summary : one line on what it does, for listings.
    argument : what it takes after ``:`` (None: nothing).
    privileged : it reads the simulator's ground truth.
    paper_key : its row of the paper's Table 1 (None: none).
    digest_of : the digest of what a spec of this kind reads (`PolicyInfo.digest_of`).
    """

    name: str
    factory: PolicyFactory
    summary: str
    argument: PolicyArgument | None = None
    privileged: bool = False
    paper_key: str | None = None
    digest_of: Callable[[str], str] | None = None

    def __post_init__(self) -> None:
        if not self.name or ":" in self.name:
            raise ValueError(f"a policy kind's name must be non-empty and hold no ':', got {self.name!r}")

    def usages(self) -> tuple[str, ...]:
        """How specs of this kind are written: ``("learned:CKPT",)``, ``("oracle",)``."""
        if self.argument is None:
            return (self.name,)
        with_argument = f"{self.name}:{self.argument.placeholder}"
        return (self.name, with_argument) if self.argument.optional else (with_argument,)

    def info(self, spec: str, argument: str | None) -> PolicyInfo:
        """The `PolicyInfo` of ``spec``, a spec of this kind with ``argument``."""
        return PolicyInfo(
            spec=spec,
            kind=self.name,
            argument=argument,
            privileged=self.privileged,
            paper_key=self.paper_key,
            argument_is_file=self.argument is not None and self.argument.is_file,
            digest_of=self.digest_of,
        )


Resolver = Callable[[str], "tuple[PolicyKind, str | None] | None"]
"""A resolver: a spec → its kind and argument, or None for a spec it does not name (a
malformed spec it does name raises `ValueError`)."""


class PolicyRegistry:
    """Names → factories of skill policies, with what benchmarks need to know of each.

    Specs are resolved by the registry's resolvers in order: first the registered names
    (``NAME`` or ``NAME:ARG``), then any added with `add_resolver`.
    """

    def __init__(self) -> None:
        self._kinds: dict[str, PolicyKind] = {}
        self._resolvers: list[tuple[Resolver, tuple[str, ...]]] = []
        self.add_resolver(self._by_name)

    def register(self, kind: PolicyKind) -> PolicyKind:
        """Add ``kind``; a name already registered is refused. Returns ``kind``."""
        if kind.name in self._kinds:
            raise ValueError(f"policy kind {kind.name!r} is registered already")
        self._kinds[kind.name] = kind
        return kind

    def add_resolver(self, resolver: Resolver, usages: tuple[str, ...] = ()) -> None:
        """Ask ``resolver`` after those added before it; ``usages`` (how its specs are written)
        join the known names an unknown spec's error lists."""
        self._resolvers.append((resolver, tuple(usages)))

    def kinds(self) -> tuple[PolicyKind, ...]:
        """The registered kinds, in the order of registration."""
        return tuple(self._kinds.values())

    def usages(self) -> tuple[str, ...]:
        """Every way of writing a known spec (``fixed-slow``, ``fixed:SPEED``, ...)."""
        registered = tuple(u for kind in self._kinds.values() for u in kind.usages())
        return registered + tuple(u for _, usages in self._resolvers for u in usages)

    def resolve(self, spec: str) -> tuple[PolicyKind, str | None]:
        """The kind ``spec`` names and its argument (None without one).

        Raises
        ------
        ValueError
            An unknown spec (the message lists the known ones), or a known kind given an
            argument it does not take or missing one it needs.
        """
        for resolver, _ in self._resolvers:
            found = resolver(spec)
            if found is not None:
                return found
        raise ValueError(f"unknown policy {spec!r}; known: {', '.join(self.usages())}")

    def info(self, spec: str) -> PolicyInfo:
        """What ``spec`` names, without building it (errors as `resolve`)."""
        kind, argument = self.resolve(spec)
        return kind.info(spec, argument)

    def build(self, spec: str, seed: int = 0, device: str = "cpu") -> Any:
        """The policy ``spec`` names, built by its kind's factory; it describes itself by its
        spec (`SkillPolicy.describe`). Errors as `resolve`, and the factory's (a bad
        checkpoint, say) before any walking."""
        kind, argument = self.resolve(spec)
        policy = kind.factory(PolicyRequest(spec, kind.name, argument, seed, device))
        policy.origin = kind.info(spec, argument)
        return policy

    def _by_name(self, spec: str) -> tuple[PolicyKind, str | None] | None:
        name, sep, argument = spec.partition(":")
        kind = self._kinds.get(name)
        if kind is None:
            return None
        wanted = kind.argument
        if sep and wanted is None:
            raise ValueError(f"policy {spec!r}: {name} takes nothing after ':'")
        if sep and not argument:
            raise ValueError(f"policy {spec!r}: give {wanted.what} after ':'")
        if not sep and wanted is not None and not wanted.optional:
            raise ValueError(f"policy {spec!r}: give {wanted.what} after ':' ({name}:{wanted.placeholder})")
        return kind, (argument if sep else None)


REGISTRY = PolicyRegistry()
"""The registry `semloco.policies.make_policy` builds from (the built-in kinds:
`semloco.policies.builtin`)."""
