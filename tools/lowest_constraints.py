"""Print a pip constraints file that pins every direct dependency at the lowest version its range allows.

The dependencies of pyproject.toml's [project] table, and of each extra named, become
``name==LOWER`` (LOWER from the range's ``>=``); pip resolves what they pull in as usual.
A requirement without a ``>=`` floor is an error: its range promises no version to test.
``--pin NAME==VERSION`` replaces a computed floor (torch: the one build pip installs here).

Usage: python tools/lowest_constraints.py [--extras dev,ray] [--pin torch==2.13.0] > lowest.txt
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]


def lower_bound(req: Requirement) -> str:
    """The version of the range's ``>=`` (the only kind of floor pyproject.toml uses)."""
    floors = [spec.version for spec in req.specifier if spec.operator == ">="]
    if len(floors) != 1:
        raise SystemExit(f"{req}: expected one '>=' lower bound, found {len(floors)}")
    return floors[0]


def lowest_pins(extras: list[str], pins: list[str]) -> list[str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    optional = project.get("optional-dependencies", {})
    unknown = [e for e in extras if e not in optional]
    if unknown:
        raise SystemExit(f"no such extra: {', '.join(unknown)} (pyproject.toml has {', '.join(optional)})")
    requirements = [Requirement(r) for r in project["dependencies"]]
    requirements += [Requirement(r) for e in extras for r in optional[e]]
    lowest = {canonicalize_name(r.name): f"{r.name}=={lower_bound(r)}" for r in requirements}
    for pin in map(Requirement, pins):
        lowest[canonicalize_name(pin.name)] = str(pin)
    return sorted(lowest.values(), key=str.lower)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--extras", default="", help="comma-separated extras to include")
    parser.add_argument("--pin", action="append", default=[], help="NAME==VERSION instead of the floor")
    args = parser.parse_args(argv)
    extras = [e for e in args.extras.split(",") if e]
    print(f"# lowest versions pyproject.toml allows ({' '.join(['[project]', *extras])}); generated")
    print("\n".join(lowest_pins(extras, args.pin)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
