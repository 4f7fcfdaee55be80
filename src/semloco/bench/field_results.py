"""Typed results of ``semloco bench field``: one `FieldResult` per walk, one `FieldSummary` per
field and policy, in a `FieldReport` (the same `JsonRecord` contract as `semloco.bench.results`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from semloco.bench.records import OMIT_NONE, JsonRecord, check_failure_count
from semloco.sim.failures import Failure


@dataclass(frozen=True, kw_only=True)
class FieldResult(JsonRecord):
    """One walk of a field by one policy.

    ``time_s`` is the time to the goal, or the time walked when the goal was not reached
    (``reached`` False: the failure budget or the time limit ended it). ``path_x_m``/``path_y_m``
    are the true trunk positions once per skill period (to 1 cm). ``controller`` is the digest
    of the controller settings walked with (None in walks stored before they were keyed).
    """

    field: str
    policy: str
    seed: int
    terrain_seed: int
    profile: str
    controller: str | None = field(default=None, metadata={OMIT_NONE: True})
    reached: bool
    time_s: float
    failures: int
    failure_log: tuple[Failure, ...] = ()
    path_length_m: float
    straight_m: float
    energy_j: float
    path_x_m: tuple[float, ...] = ()
    path_y_m: tuple[float, ...] = ()
    wall_s: float = 0.0

    def __post_init__(self):
        check_failure_count(self)
        if len(self.path_x_m) != len(self.path_y_m):
            raise ValueError("FieldResult: path_x_m and path_y_m differ in length")


@dataclass(frozen=True, kw_only=True)
class FieldSummary(JsonRecord):
    """One field and policy over its seeds: ``time_s_mean`` over the runs that reached the goal
    (None when none did), failures over all runs, failure kinds counted."""

    field: str
    policy: str
    runs: int
    reached: int
    time_s_mean: float | None
    time_s_std: float | None
    failures_per_run: tuple[int, ...]
    failures_total: int
    path_length_m_mean: float
    energy_kj_mean: float
    failure_kinds: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class FieldReport(JsonRecord):
    """``semloco bench field``: every field × policy × seed."""

    profile: str
    # the range of looks the camera saw (`semloco.envs.looks`); None: the plain look
    looks: str | None = field(default=None, metadata={OMIT_NONE: True})
    repeats: int
    fields: tuple[str, ...]
    policies: tuple[str, ...]
    wall_s: float
    summary: tuple[FieldSummary, ...]
    runs: tuple[FieldResult, ...]
