"""Fall rates of settings side by side, from `semloco bench wedges` or long-course
`semloco bench sweep` reports, with a test of each against a base setting.

Run it from the repository with the project's venv python::

    python benchmarks/fall_rate_ab.py NAME=REPORT_JSON [NAME=REPORT_JSON ...] --base NAME --out FILE

Each report holds the falls of one setting (a controller file, a contact model) on the same
courses, speeds and seeds. A sweep report (``--distance`` cells) is read class by class, as
settings ``NAME/CLASS``, counting every failure of its cells (falls, off the trail, stuck);
``--speeds`` pools only those speeds' cells, for reports swept over other speed lists.
Per setting: falls and metres pooled over its speeds, the rate per
100 m with its exact 95 % Poisson interval (`semloco.bench.stats.poisson_rate`), the falls per
speed; and against the base, the exact conditional test of two Poisson counts over (nearly)
equal distances: the chance of this few falls or fewer if both settings fell at one rate. The
JSON written holds this command.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from pathlib import Path

from semloco.bench.stats import poisson_rate


def _row(falls: int, metres: float, per_speed: dict) -> dict:
    rate = poisson_rate(falls, metres)
    return {
        "falls": falls,
        "distance_m": round(metres, 1),
        "per_100m": round(rate.rate, 2),
        "low_per_100m": round(rate.low, 3),
        "high_per_100m": round(rate.high, 3),
        "falls_per_speed": per_speed,
    }


def pooled(report: dict) -> dict:
    """A wedges report's falls over all its speeds."""
    rows = report["summary"]
    per_speed = {f"{row['speed_mps']:g}": row["falls"] for row in rows}
    return _row(sum(row["falls"] for row in rows), sum(row["distance_m"] for row in rows), per_speed)


def pooled_by_class(report: dict, speeds: list[float] | None = None) -> dict[str, dict]:
    """A long-course sweep report's failures of each class over its speeds (only ``speeds``
    where given, so that reports of other speed lists compare over the same cells)."""
    out = {}
    for name, cell in report["terrains"].items():
        rates = cell.get("fall_rates") or {}
        if not rates:
            raise ValueError(f"the sweep's class {name!r} has no long-course cells (--distance)")
        if speeds is not None:
            rates = {s: rate for s, rate in rates.items() if float(s) in speeds}
            if not rates:
                raise ValueError(f"the sweep's class {name!r} has no cell at --speeds {speeds}")
        per_speed = {speed: rate["failures"] for speed, rate in rates.items()}
        metres = sum(rate["distance_m"] for rate in rates.values())
        out[name] = _row(sum(per_speed.values()), metres, per_speed)
    return out


def fewer_by_chance(k: int, base: int, share: float) -> float:
    """P(X ≤ k) for X ~ Binomial(k + base, share): ``share`` is this setting's part of the
    pooled distance."""
    n = k + base
    return sum(math.comb(n, i) * share**i * (1.0 - share) ** (n - i) for i in range(k + 1))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("settings", nargs="+", metavar="NAME=WEDGES_JSON")
    parser.add_argument("--base", required=True, help="the setting the others are tested against")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument(
        "--speeds", type=float, nargs="+", default=None, help="sweep reports: pool only these speeds' cells"
    )
    args = parser.parse_args(argv)
    rows = {}
    for item in args.settings:
        name, sep, path = item.partition("=")
        if not sep:
            parser.error(f"{item!r} is not NAME=WEDGES_JSON")
        report = json.loads(Path(path).read_text())
        if "terrains" in report:
            for cls, row in pooled_by_class(report, args.speeds).items():
                rows[f"{name}/{cls}"] = row | {"report": path}
        else:
            rows[name] = pooled(report) | {"report": path}
    names = {name.partition("=")[0] for name in args.settings}
    if args.base not in names:
        parser.error(f"--base {args.base!r} is none of {sorted(names)}")
    for key, row in rows.items():
        base_key = args.base + key[len(key.split("/")[0]) :]  # the same class of the base
        base = rows[base_key]
        share = row["distance_m"] / (row["distance_m"] + base["distance_m"])
        row["p_this_few_at_the_base_rate"] = round(fewer_by_chance(row["falls"], base["falls"], share), 3)
    command = shlex.join(["python", "benchmarks/fall_rate_ab.py", *argv])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    report = {"command": command, "base": args.base, "settings": rows}
    args.out.write_text(json.dumps(report, indent=1) + "\n")
    for name, row in rows.items():
        print(
            f"{name:>24}: {row['falls']:3d} falls in {row['distance_m']:.0f} m, {row['per_100m']:.2f} "
            f"[{row['low_per_100m']:.2f}, {row['high_per_100m']:.2f}] per 100 m, "
            f"P(this few | base rate) {row['p_this_few_at_the_base_rate']:.3f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
