"""The policies a benchmark is handed: specs, or policy objects from Python.

A spec (``"fixed-slow"``, ``"learned:CKPT"``, ``"mylab.policies:make?speed_mps=0.9"``) is
built in the run's own process by `semloco.policies.make_policy`; its stored runs are keyed
by the spec and the digest of the file it reads. A policy object (a `SkillPolicy`, or any
object of the protocol in `semloco.policies.protocol`) travels with the run: each run walks a
deep copy of it, so runs do not share state, as runs in fresh processes do not; it is named by
`semloco.policies.protocol.policy_name` and keyed by that name and the digest of its pickle.
"""

from __future__ import annotations

import copy
import hashlib
import pickle
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from semloco.policies import SkillPolicy, make_policy, policy_info
from semloco.policies.protocol import as_policy, policy_name


@dataclass(frozen=True)
class PolicyChoice:
    """One policy of a benchmark: its ``name`` in tables and run names, the ``digest`` its stored
    runs are keyed by ("" for none) and the ``instance`` handed in (None for a spec)."""

    name: str
    digest: str = ""
    instance: Any = None

    @classmethod
    def of(cls, policy: str | Any) -> PolicyChoice:
        """The choice of a spec (its kind resolved, its file digested) or of a policy object; a
        choice made already as it is."""
        if isinstance(policy, PolicyChoice):
            return policy
        if isinstance(policy, str):
            return cls(policy, policy_info(policy).checkpoint_digest())
        return cls(policy_name(policy), _object_digest(policy), policy)

    def build(self, seed: int = 0) -> SkillPolicy:
        """The policy a run walks with: built from the spec, or a deep copy of the object."""
        if self.instance is None:
            return make_policy(self.name, seed=seed)
        return as_policy(copy.deepcopy(self.instance))


def _object_digest(policy: Any) -> str:
    try:
        blob = pickle.dumps(policy)
    except Exception:  # any object may refuse pickling: it then runs in this process only
        return ""
    return "obj-" + hashlib.sha256(blob).hexdigest()[:16]


def policy_choices(
    policies: Sequence[str | Any], check: bool = False, picklable: bool = False
) -> list[PolicyChoice]:
    """The choices of ``policies``, in order.

    Parameters
    ----------
    policies : specs, policy objects and choices made already (kept as they are).
    check : build each once (an unknown spec, a bad checkpoint or a plug-in factory that fails
        raises here, before any walking).
    picklable : the runs go to other processes: an object that does not pickle is refused.

    Raises
    ------
    ValueError
        No policies, two with one name, or one of the failures above.
    """
    if not policies:
        raise ValueError("give at least one policy")
    choices = [PolicyChoice.of(p) for p in policies]
    names = [c.name for c in choices]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(
            f"policies {twice} are given twice (an object is named by describe()['spec'] or .name)"
        )
    for choice in choices:
        if check:
            choice.build()
        if picklable and choice.instance is not None and not choice.digest:
            raise ValueError(
                f"policy {choice.name!r} cannot be pickled to worker processes: run it with workers=1 "
                "(in this process), or make it picklable"
            )
    return choices
