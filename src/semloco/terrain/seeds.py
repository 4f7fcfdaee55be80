"""Terrain seed ranges: what the policies are trained on is never what they are judged on.

A terrain seed (a layout's ``seed``, the env's ``terrain_seed``) fixes one instance of a
trail: its bumps (`semloco.terrain.heights.TerrainHeights` draws them from
``default_rng(seed)``), its texture images (texture seed ``seed * 1000 + 10 * class index +
variant``, so two terrain seeds never share a texture seed) and which texture variant each
segment shows. Three disjoint ranges keep the uses apart:

=============  =================================  ==============================================
range          terrain seeds                      used by
=============  =================================  ==============================================
DEMONSTRATION  0 … 999 999 999                    recorded demonstrations (``semloco collect``,
                                                  `semloco.demos.collect`: walk ``w`` of seed
                                                  ``s`` has terrain seed ``s * 100 003 + w``)
CALIBRATION    1 000 000 000 … 1 999 999 999      tuning the terrain (``semloco bench sweep``,
                                                  ``semloco bench wedges``): seed ``k`` → 10⁹ + k
EVALUATION     2 000 000 000 … 2 999 999 999      judging policies (``semloco bench trail``, the
                                                  closed-loop R²): seed ``k`` → 2·10⁹ + k
=============  =================================  ==============================================

The benchmarks keep their user-facing seeds (a report still says seed 0, 1, 2) and store the
terrain seed each run used beside it (``terrain_seed``). The env's own default,
``terrain_seed=0``, is the first demonstration walk's terrain: evaluate on
``EVALUATION.seed(k)`` instead.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SeedRange:
    """The terrain seeds ``start … stop − 1`` reserved for one use (``name``)."""

    name: str
    start: int
    stop: int

    def __post_init__(self):
        if not 0 <= self.start < self.stop:
            raise ValueError(
                f"seed range {self.name!r}: need 0 ≤ start < stop, got {self.start}, {self.stop}"
            )

    def __contains__(self, terrain_seed: object) -> bool:
        return isinstance(terrain_seed, int) and self.start <= terrain_seed < self.stop

    @property
    def size(self) -> int:
        return self.stop - self.start

    def seed(self, k: int) -> int:
        """The terrain seed of this range's ``k``-th instance (``k`` from 0)."""
        if not 0 <= k < self.size:
            raise ValueError(f"{self.name} seed must be within [0, {self.size}), got {k}")
        return self.start + int(k)


DEMONSTRATION = SeedRange("demonstration", 0, 1_000_000_000)
CALIBRATION = SeedRange("calibration", 1_000_000_000, 2_000_000_000)
EVALUATION = SeedRange("evaluation", 2_000_000_000, 3_000_000_000)
RANGES = (DEMONSTRATION, CALIBRATION, EVALUATION)


def range_of(terrain_seed: int) -> SeedRange | None:
    """The range holding ``terrain_seed`` (None outside every range)."""
    return next((r for r in RANGES if terrain_seed in r), None)


def check_in(expected: SeedRange, terrain_seed: int, what: str) -> int:
    """``terrain_seed`` if it lies in ``expected``, else `ValueError` naming the range it is in.

    ``what`` names the user of the seed in the message (e.g. ``"demonstration walk 3"``).
    """
    if terrain_seed in expected:
        return terrain_seed
    other = range_of(terrain_seed)
    where = f"the {other.name} range" if other is not None else "no seed range"
    raise ValueError(
        f"{what}: terrain seed {terrain_seed} lies in {where}, not in the {expected.name} range "
        f"[{expected.start}, {expected.stop}) (semloco.terrain.seeds)"
    )
