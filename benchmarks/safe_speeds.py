"""Each class's ``max_safe_speed_mps`` from several long-course sweep reports, for the catalogue.

Run it from the repository with the project's venv python::

    python benchmarks/safe_speeds.py REPORT_JSON [REPORT_JSON ...] --out FILE [--write CATALOGUE]

Each report is a `semloco bench sweep --distance` report (``sweep.json``). Where several
reports hold a cell (a class at a speed), the one walked over the most metres is taken: a
longer cell on the classes whose verdict turns on one or two falls, the whole catalogue's
shorter cells elsewhere. The safe speed is the sweep's own rule
(`semloco.bench.sweep.max_safe_speed_from_rates`): the highest speed at which it and every
slower speed make five 15 m trials all succeed with a chance of at least 0.5. Each report's
cells are counted again from its stored trials by this version's rule (`semloco.bench.sweep.recount`:
a trial short of its end in time is a ``too_slow`` failure). ``--write``
stores it in the catalogue TOML (comments kept); the JSON written holds this command, each
class's cells with the report each came from, and the catalogue's value before.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from semloco.bench.results import FallRate, SweepReport
from semloco.bench.sweep import max_safe_speed_from_rates, recount, set_catalogue_value


def longest_cells(reports: dict[Path, SweepReport]) -> dict[str, dict[str, tuple[FallRate, str]]]:
    """Class → speed → (the longest cell's rate, the report it came from), from the reports
    read (path → the report, its cells counted again by this version's rule)."""
    cells: dict[str, dict[str, tuple[FallRate, str]]] = {}
    for path, report in reports.items():
        for name, cell in report.terrains.items():
            if not cell.fall_rates:
                raise SystemExit(f"{path}: {name} has no fall rates (a sweep without --distance)")
            for speed, rate in cell.fall_rates.items():
                best = cells.setdefault(name, {}).get(speed)
                if best is None or rate.distance_m > best[0].distance_m:
                    cells[name][speed] = (rate, str(path))
    return cells


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", nargs="+", type=Path, help="long-course sweep reports (sweep.json)")
    parser.add_argument("--out", type=Path, required=True, help="the JSON written")
    parser.add_argument("--write", type=Path, metavar="CATALOGUE", help="store the safe speeds in this TOML")
    args = parser.parse_args(argv)
    missing = [str(p) for p in args.reports if not p.is_file()]
    if missing:
        raise SystemExit(f"no such report: {', '.join(missing)}")
    reports = {path: recount(SweepReport.from_json(json.loads(path.read_text()))) for path in args.reports}
    before = {
        name: cell.catalogue_max_safe_speed_mps
        for report in reports.values()
        for name, cell in report.terrains.items()
    }
    classes = {}
    for name, by_speed in longest_cells(reports).items():
        speeds = sorted(by_speed, key=float)
        rates = {s: by_speed[s][0] for s in speeds}
        classes[name] = {
            "max_safe_speed_mps": max_safe_speed_from_rates(rates, [float(s) for s in speeds]),
            "catalogue_before_mps": before[name],
            "cells": {s: {**by_speed[s][0].to_json(), "report": by_speed[s][1]} for s in speeds},
        }
    if args.write:
        text = args.write.read_text()
        for name, entry in classes.items():
            text = set_catalogue_value(text, name, "max_safe_speed_mps", entry["max_safe_speed_mps"])
        args.write.write_text(text)
    given = argv if argv is not None else sys.argv[1:]
    command = shlex.join(["python", "benchmarks/safe_speeds.py", *given])
    args.out.write_text(json.dumps({"command": command, "classes": classes}, indent=1) + "\n")
    for name, entry in classes.items():
        print(f"{name}: {entry['catalogue_before_mps']:g} -> {entry['max_safe_speed_mps']:g} m/s")


if __name__ == "__main__":
    main()
