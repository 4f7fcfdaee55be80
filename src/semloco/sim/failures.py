"""What counts as a failure, by one rule for every run: `fall_reason` and the `Failure` record.

The envs, the closed-loop walks and every benchmark decide "the robot fell" here, from ground
truth (`PrivilegedState`), so no policy can be judged by a different rule.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from semloco.robot.types import PrivilegedState

FAILURE_KINDS = ("fall", "off_trail", "stuck", "link")
"""``fall``: trunk down or tipped; ``off_trail``: left the trail sideways; ``stuck``: no progress
although asked to walk; ``link``: the robot's link (UDP) failed."""

MIN_UP_Z = 0.5
"""World-z component of the trunk's z axis below which the trunk has tipped over (> 60°)."""

MIN_TRUNK_CLEARANCE_M = 0.12
"""Trunk height above the lowest foot (less 2 cm) below which the trunk is down."""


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
    """

    kind: str
    reason: str
    x_m: float
    t_s: float | None = None
    terrain: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in FAILURE_KINDS:
            raise ValueError(f"unknown failure kind {self.kind!r}; expected one of {FAILURE_KINDS}")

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
            )
        except KeyError as err:
            raise ValueError(f"a failure record needs kind, reason and x_m; missing {err}") from err
