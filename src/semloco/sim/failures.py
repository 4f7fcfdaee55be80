"""What counts as a failure, by one rule for every run: `fall_reason` and the `Failure` record.

The envs, the closed-loop walks and every benchmark decide "the robot fell" here, from ground
truth (`PrivilegedState`), so no policy can be judged by a different rule.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from semloco.robot.types import PrivilegedState

FAILURE_KINDS = ("fall", "off_trail", "stuck", "link", "off_field")
"""``fall``: trunk down or tipped; ``off_trail``: left the trail sideways; ``stuck``: no progress
although asked to walk; ``link``: the robot's link (UDP) failed; ``off_field``: walked off the
edge of a field (`semloco.envs.tasks.FieldTask`)."""

FALL_CHECK_PERIOD_S = 0.05
"""How often the envs look for a fall (and feed `SlipWatch`): every 20 control ticks of 2.5 ms."""

MIN_UP_Z = 0.5
"""World-z component of the trunk's z axis below which the trunk has tipped over (> 60°)."""

MIN_TRUNK_CLEARANCE_M = 0.12
"""Trunk height above the lowest foot (less 2 cm) below which the trunk is down."""

FALL_CAUSES = ("slip", "bump")
"""Why a fall happened: ``slip``, a foot on the ground slid within `SLIP_LOOKBACK_S` before it;
``bump``, none did (the ground's shape or a caught swing tipped the robot)."""

SLIP_SPEED_MPS = 0.5
"""A loaded foot (`SLIP_LOAD_N`) at two samples that moved faster than this along the ground
slid. On asphalt a loaded foot moves under 0.29 m/s in 999 of 1000 samples (it rolls on its
sphere); on rock at 1.1 m/s 18 % of the samples exceed 0.3 m/s and 7 % 0.6 m/s."""

SLIP_LOAD_N = 40.0
"""Normal force above which a foot carries the robot (a trotting A1 puts ~60 N on each stance
foot); a swing foot that brushes a stone carries far less and only scuffs."""

SLIP_LOOKBACK_S = 0.5
"""How long before a fall a slide still counts as its cause."""

SLIP_UPRIGHT_Z = 0.87
"""World-z of the trunk's z axis (tilt under ~30°) above which a slide can be a cause; feet
that slide while the trunk is already tumbling are the fall, not its cause."""


def fall_reason(truth: PrivilegedState) -> str | None:
    """Why the robot has fallen, or None while it has not.

    Fallen: trunk, hip or thigh touching the ground, the trunk tipped over by more than 60°, or
    the trunk less than `MIN_TRUNK_CLEARANCE_M` above the ground under the feet.
    """
    if truth.trunk_ground_contact:
        return "trunk, hip or thigh touched the ground"
    _, qx, qy, _ = truth.base_quat_wxyz
    if 1.0 - 2.0 * (qx * qx + qy * qy) < MIN_UP_Z:
        return "trunk tipped over"
    ground_z = float(np.min(truth.foot_pos_world_m[:, 2])) - 0.02
    if truth.base_pos_m[2] - max(ground_z, 0.0) < MIN_TRUNK_CLEARANCE_M:
        return "trunk too low"
    return None


@dataclass(frozen=True)
class Failure:
    """One failure: what happened (``kind``, ``reason``), where and when, on which terrain.

    Attributes
    ----------
    kind : str
        One of `FAILURE_KINDS`.
    reason : str
        A sentence a person reads, e.g. ``"trunk tipped over"``.
    x_m : float
        Distance along the trail (world x) where it happened.
    t_s : float or None
        Episode time of the failure; None in results stored before it was recorded.
    terrain : str or None
        Terrain class under the robot; None where unknown (a real robot, old results).
    cause : str or None
        For a fall, one of `FALL_CAUSES` (`SlipWatch`); None for other kinds and old results.
    y_m : float or None
        World y where it happened, on a field; None on a trail (its x is the place).
    """

    kind: str
    reason: str
    x_m: float
    t_s: float | None = None
    terrain: str | None = None
    cause: str | None = None
    y_m: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in FAILURE_KINDS:
            raise ValueError(f"unknown failure kind {self.kind!r}; expected one of {FAILURE_KINDS}")
        if self.cause is not None and (self.kind != "fall" or self.cause not in FALL_CAUSES):
            raise ValueError(f"cause {self.cause!r} needs kind 'fall' and one of {FALL_CAUSES}")

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict; the keys left unknown (None) are omitted."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Failure:
        """Read a failure written by `to_json` (or an env's ``info["failure"]`` dict)."""
        try:
            return cls(
                kind=str(data["kind"]),
                reason=str(data["reason"]),
                x_m=float(data["x_m"]),
                t_s=None if data.get("t_s") is None else float(data["t_s"]),
                terrain=None if data.get("terrain") is None else str(data["terrain"]),
                cause=None if data.get("cause") is None else str(data["cause"]),
                y_m=None if data.get("y_m") is None else float(data["y_m"]),
            )
        except KeyError as err:
            raise ValueError(f"a failure record needs kind, reason and x_m; missing {err}") from err


class SlipWatch:
    """Tells a slip from a bump: did a foot on the ground slide shortly before the fall?

    `sample` is fed the ground truth at the env's fall checks (every `FALL_CHECK_PERIOD_S`). A foot loaded
    above `SLIP_LOAD_N` at two consecutive samples whose horizontal position moved faster
    than `SLIP_SPEED_MPS` between them, with the trunk still upright (`SLIP_UPRIGHT_Z`), slid;
    a planted foot only rolls on its sphere (a few cm/s).
    `cause` calls a fall at ``t_s`` a ``"slip"`` when a slide ended within `SLIP_LOOKBACK_S`
    before it, else a ``"bump"``. It only watches: nothing in the physics or the failure rule
    depends on it.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the samples (a new placement of the robot)."""
        self._t_s: float | None = None
        self._feet_xy = np.zeros((4, 2))
        self._touching = np.zeros(4, bool)
        self.last_slide_s: float | None = None
        """Time of the last sample that ended a slide; None when none has yet."""

    def sample(self, truth: PrivilegedState, t_s: float) -> None:
        """Compare the feet with the previous sample (at most 0.2 s old)."""
        # a source without foot forces cannot tell a loaded foot: it reports no slide
        touching = np.zeros(4, bool) if truth.foot_force_n is None else truth.foot_force_n > SLIP_LOAD_N
        feet_xy = truth.foot_pos_world_m[:, :2]
        _, qx, qy, _ = truth.base_quat_wxyz
        upright = 1.0 - 2.0 * (qx * qx + qy * qy) >= SLIP_UPRIGHT_Z
        if upright and self._t_s is not None and 0.0 < t_s - self._t_s <= 0.2:
            planted = touching & self._touching
            speed = np.linalg.norm(feet_xy - self._feet_xy, axis=1) / (t_s - self._t_s)
            if np.any(speed[planted] > SLIP_SPEED_MPS):
                self.last_slide_s = t_s
        self._t_s, self._touching = t_s, touching
        self._feet_xy = feet_xy.copy()

    def cause(self, t_s: float) -> str:
        """``"slip"`` or ``"bump"`` for a fall at ``t_s``."""
        slid = self.last_slide_s is not None and t_s - self.last_slide_s <= SLIP_LOOKBACK_S
        return "slip" if slid else "bump"
