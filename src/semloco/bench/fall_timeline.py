"""What the fall rules read: a failure's `Timeline`, and what they say: `RuleHit`, `Diagnosis`.

`semloco.bench.replay.Replay.timeline` makes a timeline of a stored record; the rule set
(`semloco.bench.fall_rules`) and its figure (`semloco.bench.figures.forensics`) read it. Pure
numpy: constructed timelines test the rules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

LEGS = ("FR", "FL", "RR", "RL")
JOINTS = tuple(f"{leg}_{kind}" for leg in LEGS for kind in ("hip", "thigh", "calf"))
LEG_MODES = ("swing", "stance", "early_contact", "lost_contact")
"""`semloco.control.LegMode` values, by code."""

FALLING_TILT_DEG = 30.0
"""Trunk tilt from vertical beyond which the robot is falling (`semloco.sim.failures.SLIP_UPRIGHT_Z`):
the rules read no tick from then on."""


@dataclass(frozen=True, eq=False)
class Timeline:
    """A failure's last ticks, as the rules read them (rows oldest first; ``n`` rows).

    Attributes
    ----------
    kind, reason, terrain : the failure's (`semloco.sim.failures.Failure`).
    failure_t_s : the failure's episode time.
    put_backs, placed_t_s : failures put back before it; time of the last placement.
    dt_s : the tick period.
    t_s : (n,) episode times.
    tilt_deg : (n,) true trunk tilt from vertical.
    trunk_contact : (n,) bool, trunk, hip or thigh touching the ground.
    height_m, height_est_m : (n,) true trunk height above the ground under it; the
        controller's estimate (above its estimated ground plane).
    v_true_mps, v_est_mps : (n, 3) true and estimated trunk velocity (world).
    attitude_error_deg : (n,) angle between the true and the measured trunk z axes.
    controlled : (n,) bool, the controller ran the tick (walking or balancing).
    leg_mode : (n, 4) int, `LEG_MODES` codes.
    phase_rad : (n, 4) each leg's scheduler phase (stance when ≥ π).
    foot_force_n : (n, 4) true normal load of each foot (the ground's force along its normals).
    sensed_force_n : (n, 4) the foot-force readings the controller read.
    contact_force_threshold_n, early_contact_after : the scheduler's settings.
    wall_force_n : (n, 4) the largest force of a foot contact with a horizontal normal
        (`WALL_NORMAL_Z`; 0: none).
    squeeze_n : (n, 4) Σ fᵢ − |Σ fᵢ nᵢ| over the foot's contacts.
    slip_mps : (n, 4) horizontal speed of each foot.
    foot_pos_m : (n, 4, 3) true foot positions.
    drag_force_n : (n, 4) the vegetation layer's force on each foot (magnitude).
    drag_caught : (n, 4) bool, the layer's stems hold the foot.
    tau_nm, tau_limit_nm : (n, 12) delivered torque, and the envelope's limit at the joint's
        speed in the torque's direction.
    mpc_found : (n,) 1 solved, 0 not, NaN not run; ``mpc_variables`` (n,) its size;
        ``mpc_iterations`` (n,) its solver's iterations (None: not recorded).
    mpc_force_n : (n, 4, 3) its step-0 forces (ground frame).
    friction_coef, fz_max_n : its pyramid's μ and normal-force ceiling.
    skill : (n, 5) commanded speed, yaw rate, SF, SH, BH.
    foot_terrain : (n, 4) int, index into ``terrain_names`` of the class under each foot.
    ground_z_m : (n, 4) the ground's height under each foot.
    """

    kind: str
    reason: str
    terrain: str | None
    failure_t_s: float
    put_backs: int
    placed_t_s: float
    dt_s: float
    t_s: np.ndarray
    tilt_deg: np.ndarray
    trunk_contact: np.ndarray
    height_m: np.ndarray
    height_est_m: np.ndarray
    v_true_mps: np.ndarray
    v_est_mps: np.ndarray
    attitude_error_deg: np.ndarray
    controlled: np.ndarray
    leg_mode: np.ndarray
    phase_rad: np.ndarray
    foot_force_n: np.ndarray
    sensed_force_n: np.ndarray
    wall_force_n: np.ndarray
    squeeze_n: np.ndarray
    slip_mps: np.ndarray
    foot_pos_m: np.ndarray
    drag_force_n: np.ndarray
    drag_caught: np.ndarray
    tau_nm: np.ndarray
    tau_limit_nm: np.ndarray
    mpc_found: np.ndarray
    mpc_variables: np.ndarray
    mpc_force_n: np.ndarray
    skill: np.ndarray
    contact_force_threshold_n: float = 12.0
    early_contact_after: float = 0.6
    friction_coef: float = 0.45
    fz_max_n: float = 300.0
    foot_terrain: np.ndarray | None = None
    terrain_names: tuple[str, ...] = ()
    ground_z_m: np.ndarray | None = None
    mpc_iterations: np.ndarray | None = None
    x_m: float | None = None
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t_s)

    def ticks(self, seconds: float) -> int:
        """How many ticks ``seconds`` spans (at least 1)."""
        return max(1, math.ceil(seconds / self.dt_s - 1e-9))

    @property
    def upright(self) -> np.ndarray:
        """(n,) bool, the ticks the rules read: trunk up and off the ground."""
        return (self.tilt_deg < FALLING_TILT_DEG) & ~self.trunk_contact

    @property
    def swing_progress(self) -> np.ndarray:
        """(n, 4) progress through the current swing (phase < π) or stance half, in [0, 1)."""
        return (self.phase_rad % math.pi) / math.pi

    @property
    def scheduled_stance(self) -> np.ndarray:
        return self.phase_rad >= math.pi

    def arrays(self) -> dict[str, Any]:
        """The per-tick fields by name (for figures and summaries)."""
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if isinstance(getattr(self, f.name), np.ndarray)
        }


@dataclass(frozen=True)
class RuleHit:
    """A triggered rule: its onset, where (a leg or joint name, or ""), the peak of its measure."""

    rule: str
    t_s: float
    where: str
    value: float
    text: str

    def to_json(self) -> dict[str, Any]:
        return {"rule": self.rule, "t_s": round(self.t_s, 4), "where": self.where,
                "value": round(float(self.value), 4), "text": self.text}  # fmt: skip


@dataclass(frozen=True)
class Diagnosis:
    """A failure's root cause (a rule name or `UNEXPLAINED`) and every triggered rule, by onset
    (``standing``: those already holding at the record's first tick)."""

    cause: str
    hits: tuple[RuleHit, ...]
    standing: tuple[str, ...] = ()

    @property
    def root(self) -> RuleHit | None:
        return next((h for h in self.hits if h.rule == self.cause), None)

    def to_json(self) -> dict[str, Any]:
        return {
            "cause": self.cause,
            "hits": [h.to_json() for h in self.hits],
            "standing": list(self.standing),
        }


# --- helpers -------------------------------------------------------------------------------------
def held_onset(mask: np.ndarray, hold: int) -> tuple[int, int] | None:
    """The earliest (row, column) where ``mask`` (n,) or (n, k) starts a run of at least ``hold``
    True rows; None without one."""
    m = np.asarray(mask, bool)
    m = m[:, None] if m.ndim == 1 else m
    best: tuple[int, int] | None = None
    for col in range(m.shape[1]):
        edges = np.diff(np.concatenate([[0], m[:, col].astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        ok = np.flatnonzero(ends - starts >= hold)
        if ok.size and (best is None or starts[ok[0]] < best[0]):
            best = (int(starts[ok[0]]), col)
    return best


def moving_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` rows (fewer at the start), along axis 0."""
    c = np.cumsum(np.asarray(x, float), axis=0)
    out = c.copy()
    out[window:] = c[window:] - c[:-window]
    counts = np.minimum(np.arange(1, len(x) + 1), window).reshape(-1, *([1] * (np.ndim(x) - 1)))
    return out / counts
