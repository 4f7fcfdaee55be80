"""The one failure judge of every env: the stuck rule and the failure count after put-backs.

A fall is the backend's to see (`semloco.sim.failures.fall_reason` on the simulator's truth,
the estimated trunk height on a robot); leaving the course is the task's; being *stuck* is
judged here, by one rule for every task and policy: less than ``stuck_progress_m`` made good
over ``stuck_window_s`` while the command asked for at least `STUCK_MIN_ASKED_MPS`. What
"made good" means is the task's (metres gained along a trail, metres moved on a field).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from semloco.envs.config import STUCK_MIN_ASKED_MPS


@dataclass(frozen=True)
class Pose:
    """Where a robot stands on the ground: position (m) and heading (rad, 0 along +x)."""

    x_m: float
    y_m: float
    heading_rad: float = 0.0


class StuckRule:
    """Trapped: less than ``progress_m`` made good over ``window_s`` while asked to walk.

    Parameters
    ----------
    window_s, progress_m : the rule's window and the progress it needs.
    made_good : the task's measure of progress from one position (x, y) to another, and the
        verb its reason uses (``"gained"``, ``"moved"``).
    """

    def __init__(
        self,
        window_s: float,
        progress_m: float,
        made_good: Callable[[tuple[float, float], tuple[float, float]], float],
        verb: str,
    ):
        self.window_s, self.progress_m = float(window_s), float(progress_m)
        self.made_good, self.verb = made_good, verb
        self._log: deque[tuple[float, tuple[float, float]]] = deque()

    def restart(self, t_s: float, xy: tuple[float, float]) -> None:
        """Start watching afresh from ``xy`` at ``t_s`` (a reset or a put-back)."""
        self._log = deque([(t_s, xy)])

    def check(self, t_s: float, xy: tuple[float, float], asked_mps: float | None) -> str | None:
        """Record ``xy`` at ``t_s``; the reason when the robot is stuck, else None.

        ``asked_mps`` is the commanded speed (None: a raw motor command, which always asks).
        """
        self._log.append((t_s, xy))
        asked = asked_mps is None or asked_mps >= STUCK_MIN_ASKED_MPS
        while self._log and self._log[0][0] < t_s - self.window_s:
            t0, xy0 = self._log.popleft()
            made = self.made_good(xy0, xy)
            if asked and t_s - t0 >= self.window_s and made < self.progress_m:
                return f"{self.verb} {made:.2f} m in {self.window_s:.0f} s"
        return None


class FailureLog:
    """Failures so far and how many the operator puts back before one ends the episode."""

    def __init__(self, max_failures: int):
        if not (isinstance(max_failures, int | np.integer) and max_failures >= 0):
            raise ValueError(f"max_failures must be an integer ≥ 0, got {max_failures!r}")
        self.max_failures = int(max_failures)
        self.reset()

    def reset(self) -> None:
        self.failures: list[dict] = []

    def record(self, failure: dict) -> bool:
        """Count ``failure``; True when the budget allows putting the robot back."""
        self.failures.append(dict(failure))
        return len(self.failures) <= self.max_failures

    def info(self) -> dict:
        """``failures`` (the count) and ``failure_log`` (copies of the records)."""
        return {"failures": len(self.failures), "failure_log": [dict(f) for f in self.failures]}
