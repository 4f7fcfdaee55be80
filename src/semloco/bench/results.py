"""Typed benchmark results: one frozen record per run, per table row and per report.

Every record is a frozen dataclass with ``to_json()`` (a JSON-able dict, keys in field order)
and ``from_json()`` (its inverse, which also reads results stored by earlier versions: a field
with a default may be missing, and keys no field knows, like a hand-written ``note``, are
ignored). The JSON is the stored and printed contract (``--json``, ``trail.json``,
``runs/<slug>.json``), so field names and order follow it.

- ``semloco bench trail``: one run is a `TrailResult`; the report a `TrailReport` with one
  `TrailSummary` row per policy.
- ``semloco bench sweep``: one trial is a `SweepTrial`; the report a `SweepReport` with one
  `SweepCell` per class (and a `LearnedSpeedCell` per class when a learned policy was walked).
- ``semloco bench wedges``: one walk is a `WedgeResult`; the report a `WedgeReport` with one
  `WedgeSummary` row per speed.
- ``semloco bench unseen``: one `UnseenRow` per trail and policy in an `UnseenReport`.
- ``semloco bench policy --closed-loop``: a `ClosedLoopResult` with one `SegmentSpeed` per
  trail segment.

A failure inside a run is a `semloco.sim.failures.Failure`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from semloco.bench.records import OMIT_NONE, JsonRecord, check_failure_count
from semloco.sim.failures import FALL_CAUSES, Failure


@dataclass(frozen=True, kw_only=True)
class TrailPath(JsonRecord):
    """The walked path, thinned to at most 600 points: world x and y (m)."""

    x_m: tuple[float, ...]
    y_m: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.x_m) != len(self.y_m) or not self.x_m:
            raise ValueError(f"a path needs as many x as y values (≥ 1): {len(self.x_m)}, {len(self.y_m)}")


@dataclass(frozen=True, kw_only=True)
class TrailResult(JsonRecord):
    """One policy on one trail instance (`semloco.bench.trail.run_one`).

    The fields up to ``looks`` are the run's spec as its stored key holds it
    (`semloco.bench.trail.TrailRun`, `semloco.bench.runner.spec_fields`; ``terrain_seed``, the
    terrain seed the run walked, is None in runs stored before it was kept; ``controller``, the
    digest of the controller settings, in runs stored before they were keyed). ``failures`` is
    the count of ``failure_log``; ``speed_by_terrain_mps`` the mean speed over each class, in
    the order the classes were first walked; ``energy_j`` the motor work Σ|τ·q̇|·dt;
    ``wall_s`` the run's own computing time.
    """

    policy: str
    trail: str
    seed: int
    physics: str = ""  # absent in runs stored before the digests were keyed
    checkpoint: str = ""
    terrain_seed: int | None = field(default=None, metadata={OMIT_NONE: True})
    profile: str | None = field(
        default=None, metadata={OMIT_NONE: True}
    )  # None: stored before profiles (ideal)
    # who steered (`semloco.bench.trail.STEERING`); None: stored before it was chosen (odometry)
    steering: str | None = field(default=None, metadata={OMIT_NONE: True})
    controller: str | None = field(default=None, metadata={OMIT_NONE: True})
    # the camera's range of looks (`semloco.envs.looks.looks_key`); None: the plain look
    looks: str | None = field(default=None, metadata={OMIT_NONE: True})
    trail_length_m: float
    completed: bool
    traversal_time_s: float
    failures: int
    failure_log: tuple[Failure, ...]
    mean_speed_mps: float
    mean_command_mps: float
    speed_by_terrain_mps: dict[str, float]
    energy_j: float
    path: TrailPath
    wall_s: float
    # the policy read the simulator's ground truth; None: stored before it was kept
    privileged: bool | None = field(default=None, metadata={OMIT_NONE: True})

    def __post_init__(self) -> None:
        check_failure_count(self)
        if not self.traversal_time_s >= 0.0:
            raise ValueError(f"traversal_time_s must be ≥ 0, got {self.traversal_time_s}")

    @property
    def reached_m(self) -> float:
        """Where the run ended (world x, m)."""
        return self.path.x_m[-1]

    @property
    def walked_m(self) -> float:
        """The metres the run walked, from the first point of its path to where it ended."""
        return float(self.reached_m - self.path.x_m[0])


@dataclass(frozen=True, kw_only=True)
class TrailSummary(JsonRecord):
    """One policy's row of the trail report: its runs over every seed, and the paper's figures.

    ``paper_time_min`` is None where the paper writes ∞ (or has no row: then
    ``paper_failures`` is None too); ``paper_failures`` may be a text such as ``"10+"``.
    ``failure_causes`` counts the failures of every seed by kind and terrain class, e.g.
    ``{"stuck on deep_grass": 7, "fall on gravel": 1}``; ``fall_causes`` counts the falls by
    cause and class, e.g. ``{"bump on gravel": 1}`` (`semloco.sim.failures.FALL_CAUSES`).
    ``distance_km`` is the distance the runs walked in all, and ``failures_per_km`` with
    ``failures_per_km_low`` and ``failures_per_km_high`` the failures per kilometre over it
    with their exact 95 % Poisson interval (`semloco.bench.stats.poisson_rate`); reports
    written before them lack the four. ``privileged``: the policy read the simulator's ground
    truth (tables mark it), None where its runs were stored before it was kept;
    ``time_min_low`` and ``time_min_high`` the mean time's 95 % bootstrap interval over the
    runs (`semloco.bench.stats.bootstrap_mean`).
    """

    policy: str
    runs: int
    time_min_mean: float
    time_min_std: float
    failures_mean: float
    failures_total: int
    completed_without_failure: int
    completed: int
    reached_m_min: float
    mean_speed_mps: float
    energy_kj_mean: float
    speed_by_terrain_mps: dict[str, float]
    paper_time_min: float | None
    paper_failures: int | str | None
    # "<kind> on <terrain>" → count over every seed; absent in reports written before it
    failure_causes: dict[str, int] | None = field(default=None, metadata={OMIT_NONE: True})
    # "<slip|bump> on <terrain>" → count of falls; absent where no fall recorded a cause
    fall_causes: dict[str, int] | None = field(default=None, metadata={OMIT_NONE: True})
    distance_km: float | None = field(default=None, metadata={OMIT_NONE: True})
    failures_per_km: float | None = field(default=None, metadata={OMIT_NONE: True})
    failures_per_km_low: float | None = field(default=None, metadata={OMIT_NONE: True})
    failures_per_km_high: float | None = field(default=None, metadata={OMIT_NONE: True})
    # the policy read the simulator's ground truth; None: runs stored before it was kept
    privileged: bool | None = field(default=None, metadata={OMIT_NONE: True})
    # the mean time's 95 % bootstrap interval over the runs (min); None: reports before it
    time_min_low: float | None = field(default=None, metadata={OMIT_NONE: True})
    time_min_high: float | None = field(default=None, metadata={OMIT_NONE: True})

    def __post_init__(self) -> None:
        if not 0 <= self.completed <= self.runs:
            raise ValueError(f"{self.policy}: completed = {self.completed} of {self.runs} runs")


@dataclass(frozen=True, kw_only=True)
class TrailReport(JsonRecord):
    """``semloco bench trail``'s report (``trail.json``): every run and one row per policy.

    ``profile`` is the simulated robot every run walked (reports written before profiles
    existed walked the ``"ideal"`` one); ``steering`` who steered them.
    """

    trail: str
    profile: str | None = field(
        default=None, metadata={OMIT_NONE: True}
    )  # None: stored before profiles (ideal)
    # who steered every run (`semloco.bench.trail.STEERING`); None: before it was chosen (odometry)
    steering: str | None = field(default=None, metadata={OMIT_NONE: True})
    # the range of looks the camera saw (`semloco.envs.looks`); None: the plain look
    looks: str | None = field(default=None, metadata={OMIT_NONE: True})
    repeats: int
    workers: int
    wall_s: float
    summary: tuple[TrailSummary, ...]
    runs: tuple[TrailResult, ...]

    def __post_init__(self) -> None:
        if self.repeats < 1 or self.workers < 1:
            raise ValueError(f"repeats and workers must be ≥ 1, got {self.repeats}, {self.workers}")


@dataclass(frozen=True, kw_only=True)
class SweepTrial(JsonRecord):
    """One sweep trial (`semloco.bench.sweep.run_trial`): a class's course at one speed.

    ``failure`` is the failure's kind (`semloco.sim.failures.FAILURE_KINDS`) or ``"too_slow"``
    (the class's stretch not crossed in twice the nominal time); None on success.
    ``terrain_seed`` is the terrain seed walked (None in trials stored before it was kept).
    ``cause`` is a fall's cause (`semloco.sim.failures.FALL_CAUSES`: ``"bump"`` or ``"slip"``);
    None for other failures, successes and trials stored before it was kept.

    A long-course trial (``semloco bench sweep --distance``) puts the robot back after each
    failure and walks on: ``distance_m`` is the class's stretch it walked (m) and
    ``failure_kinds`` every failure's kind in order (a fall as ``"fall:bump"`` / ``"fall:slip"``
    where its cause is known); ``failure`` and ``cause`` are the first failure's. Both are None
    in a classic trial (one crossing, ended by the first failure). A long-course trial's
    ``success`` says only that the judge logged no failure: its cell
    (`semloco.bench.sweep.sweep_cell`) also counts a trial short of its stretch as
    ``"too_slow"``, and no success.
    """

    terrain: str
    speed_mps: float
    trial: int
    terrain_seed: int | None = field(default=None, metadata={OMIT_NONE: True})
    profile: str | None = field(
        default=None, metadata={OMIT_NONE: True}
    )  # None: stored before profiles (ideal)
    success: bool
    failure: str | None
    cause: str | None = field(default=None, metadata={OMIT_NONE: True})
    x_m: float
    time_s: float
    distance_m: float | None = field(default=None, metadata={OMIT_NONE: True})
    failure_kinds: tuple[str, ...] | None = field(default=None, metadata={OMIT_NONE: True})

    def __post_init__(self) -> None:
        if self.failure_kinds is not None and (bool(self.failure_kinds) == self.success):
            raise ValueError(f"a trial succeeds exactly when it has no failure, got {self.failure_kinds!r}")
        if self.success != (self.failure is None):
            raise ValueError(f"a trial succeeds exactly when it has no failure, got {self.failure!r}")
        if self.cause is not None and (self.failure != "fall" or self.cause not in FALL_CAUSES):
            raise ValueError(
                f"cause {self.cause!r} needs a fall and one of {FALL_CAUSES}, got failure {self.failure!r}"
            )


@dataclass(frozen=True, kw_only=True)
class FallRate(JsonRecord):
    """A long-course sweep cell's failures as a rate (`semloco.bench.stats.poisson_rate`).

    ``failures`` over ``distance_m`` metres of the class give ``per_100m`` with its exact 95 %
    Poisson interval [``low_per_100m``, ``high_per_100m``]; ``p_all_of_five`` is the chance
    that five trials of ``trial_m`` metres all succeed under that rate, with the interval
    [``p_all_of_five_low``, ``p_all_of_five_high``] from the rate's; ``kinds`` counts the
    failures by kind (``"fall:bump"``, ``"stuck"``, ...).
    """

    failures: int
    distance_m: float
    per_100m: float
    low_per_100m: float
    high_per_100m: float
    trial_m: float
    p_all_of_five: float
    p_all_of_five_low: float
    p_all_of_five_high: float
    kinds: dict[str, int]


@dataclass(frozen=True, kw_only=True)
class SweepCell(JsonRecord):
    """One class's entry of the sweep report: its success rate at every speed and its verdict.

    ``success_rate`` is keyed by the speed as written by ``str(speed)`` (``"0.5"``);
    ``failures`` lists the failure kinds seen; ``max_safe_speed_mps`` is the measured safe
    speed and ``catalogue_max_safe_speed_mps`` the catalogue's at the time of the sweep.
    ``fall_causes`` counts the falls by cause (``{"bump": 2, "slip": 1}``); None where no
    fall's cause is known (no falls, or trials stored before causes were kept).
    ``fall_rates`` (long-course sweeps only) gives each speed's failures per 100 m with its
    interval, keyed like ``success_rate``. ``success_interval`` gives each success rate's
    95 % Wilson interval ``[low, high]`` (`semloco.bench.stats.wilson`), keyed like it; None
    in reports written before it.
    """

    success_rate: dict[str, float]
    failures: tuple[str, ...]
    max_safe_speed_mps: float
    catalogue_max_safe_speed_mps: float
    fall_causes: dict[str, int] | None = field(default=None, metadata={OMIT_NONE: True})
    fall_rates: dict[str, FallRate] | None = field(default=None, metadata={OMIT_NONE: True})
    success_interval: dict[str, tuple[float, float]] | None = field(default=None, metadata={OMIT_NONE: True})

    def __post_init__(self) -> None:
        bad = {s: r for s, r in self.success_rate.items() if not 0.0 <= r <= 1.0}
        if bad:
            raise ValueError(f"success rates must lie in [0, 1], got {bad}")

    def rate(self, speed_mps: float) -> float:
        """The success rate at ``speed_mps`` (one of the sweep's speeds)."""
        return self.success_rate[str(speed_mps)]


@dataclass(frozen=True, kw_only=True)
class LearnedSpeedCell(JsonRecord):
    """A learned policy on one class's course (`semloco.bench.sweep.learned_speeds`)."""

    mean_speed_mps: float
    failures: int


@dataclass(frozen=True, kw_only=True)
class SweepReport(JsonRecord):
    """``semloco bench sweep``'s report (``sweep.json``): one `SweepCell` per class.

    ``learned`` (the learned policy's speed per class) is written only when measured;
    ``profile`` is the simulated robot (``"ideal"`` in sweeps stored before profiles existed).
    """

    profile: str | None = field(
        default=None, metadata={OMIT_NONE: True}
    )  # None: stored before profiles (ideal)
    speeds_mps: tuple[float, ...]
    trials: int
    swing_height_m: float | None = None  # absent in sweeps stored before it could be set
    distance_m: float | None = field(default=None, metadata={OMIT_NONE: True})  # long-course: per cell
    # who steered every trial (`semloco.bench.steering.SWEEP_STEERING`); None: before it was chosen (none)
    steering: str | None = field(default=None, metadata={OMIT_NONE: True})
    terrains: dict[str, SweepCell]
    runs: tuple[SweepTrial, ...]
    wall_s: float
    learned: dict[str, LearnedSpeedCell] | None = field(default=None, metadata={OMIT_NONE: True})

    def __post_init__(self) -> None:
        if self.trials < 1 or not self.speeds_mps:
            raise ValueError(f"a sweep needs ≥ 1 trial and ≥ 1 speed, got {self.trials}, {self.speeds_mps}")


@dataclass(frozen=True, kw_only=True)
class WedgeResult(JsonRecord):
    """One walk of ``semloco bench wedges`` (`semloco.bench.wedges.run_one`).

    The fields up to ``controller`` are the run's spec as its stored key holds it
    (`semloco.bench.wedges.WedgeRun`, `semloco.bench.runner.spec_fields`; ``terrain_seed`` and
    ``controller`` None in runs stored before they were kept).
    """

    trail: str
    speed_mps: float
    seed: int
    physics: str = ""
    terrain_seed: int | None = field(default=None, metadata={OMIT_NONE: True})
    profile: str | None = field(
        default=None, metadata={OMIT_NONE: True}
    )  # None: stored before profiles (ideal)
    foot_contact: str = "hfield"  # what the feet stood on (`semloco.terrain.world.WorldConfig`)
    catalogue: str | None = field(default=None, metadata={OMIT_NONE: True})  # None: the shipped one
    controller: str | None = field(default=None, metadata={OMIT_NONE: True})
    distance_m: float
    wedges: int
    failures: int
    failure_log: tuple[Failure, ...]
    peak_foot_force_n: float
    wall_s: float

    def __post_init__(self) -> None:
        check_failure_count(self)
        if self.wedges < 0:
            raise ValueError(f"wedges must be ≥ 0, got {self.wedges}")


@dataclass(frozen=True, kw_only=True)
class WedgeSummary(JsonRecord):
    """One speed's row of the wedge report: its walks over every seed, per 100 m."""

    speed_mps: float
    distance_m: float
    wedges: int
    wedges_per_100m: float
    failures: int
    failures_per_100m: float
    falls: int = 0  # the failures that were falls (0 in reports stored before they were split)
    falls_per_100m: float = 0.0


@dataclass(frozen=True, kw_only=True)
class WedgeReport(JsonRecord):
    """``semloco bench wedges``'s report (``wedges.json``); ``profile`` is the simulated robot."""

    trail: str
    profile: str | None = field(
        default=None, metadata={OMIT_NONE: True}
    )  # None: stored before profiles (ideal)
    foot_contact: str = "hfield"
    catalogue: str | None = field(default=None, metadata={OMIT_NONE: True})  # None: the shipped one
    seeds: int
    force_n: float
    hold_s: float
    wall_s: float
    summary: tuple[WedgeSummary, ...]
    runs: tuple[WedgeResult, ...]


@dataclass(frozen=True, kw_only=True)
class SegmentSpeed(JsonRecord):
    """One trail segment of a closed-loop comparison: mean commanded speeds, m/s."""

    segment: int
    terrain: str
    demonstrator_mps: float
    policy_mps: float


@dataclass(frozen=True, kw_only=True)
class ClosedLoopResult(JsonRecord):
    """``semloco bench policy --closed-loop`` (`semloco.bench.policy_eval.closed_loop_r2`):
    per-segment R² of the policy's speeds against the demonstrator's, and the walk's failures;
    ``terrain_seed`` the terrain seed walked (None in results stored before it was kept)."""

    trail: str
    r2: float
    failures: int
    failure_log: tuple[Failure, ...]
    time_s: float
    segments: tuple[SegmentSpeed, ...]
    terrain_seed: int | None = field(default=None, metadata={OMIT_NONE: True})
    profile: str | None = field(default=None, metadata={OMIT_NONE: True})  # None: before profiles: ideal

    def __post_init__(self) -> None:
        check_failure_count(self)


@dataclass(frozen=True, kw_only=True)
class UnseenRow(JsonRecord):
    """One trail and policy: its runs' mean speed (± std over seeds), failures and the paper's
    figure (None for a trail the paper has no row for)."""

    trail: str
    policy: str
    runs: int
    length_m: float
    mean_speed_mps: float
    mean_speed_std_mps: float
    failures_total: int
    speed_by_terrain_mps: dict[str, float]
    paper_terrain: str | None
    paper_length_km: float | None
    paper_mean_speed_mps: float | None


@dataclass(frozen=True, kw_only=True)
class UnseenReport(JsonRecord):
    """``semloco bench unseen``'s report (``unseen.json``)."""

    profile: str
    # who steered (`semloco.bench.trail.STEERING`); None: before it was chosen (odometry)
    steering: str | None = field(default=None, metadata={OMIT_NONE: True})
    # the range of looks the camera saw (`semloco.envs.looks`); None: the plain look
    looks: str | None = field(default=None, metadata={OMIT_NONE: True})
    repeats: int
    rows: tuple[UnseenRow, ...]
    wall_s: float
