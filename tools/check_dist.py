"""Check a built sdist and wheel: named for the package's version, holding every module and data file.

The wheel must hold every module under src/semloco/ and every file of the data folders that
pyproject.toml force-includes (assets/, envs/, train/, as semloco/_data/...: the A1 model,
the shipped weights, terrains, trails, fields, recipes); its metadata's version is the one
written in src/semloco/_version.py. The sdist must hold the same sources and data under its
top folder, and pyproject.toml, so that a wheel built from it is complete too.

Usage: python tools/check_dist.py DIST_DIR   (the folder `python -m build` wrote)
"""

from __future__ import annotations

import runpy
import sys
import tarfile
import tomllib
import zipfile
from email.parser import Parser
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SKIPPED = ("__pycache__", ".pyc")


def package_version() -> str:
    """The version string of src/semloco/_version.py, read without importing the package."""
    return runpy.run_path(str(ROOT / "src" / "semloco" / "_version.py"))["__version__"]


def files_under(folder: Path) -> list[Path]:
    """Every file under ``folder``, relative to the repository root (no caches)."""
    return sorted(
        p.relative_to(ROOT)
        for p in folder.rglob("*")
        if p.is_file() and not any(part.endswith(SKIPPED) for part in p.parts)
    )


def expected_in_wheel() -> dict[str, Path]:
    """Path inside the wheel → source file, for the modules and the force-included data."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    wheel = config["tool"]["hatch"]["build"]["targets"]["wheel"]
    expected = {}
    for package in wheel["packages"]:
        top = Path(package).name
        for path in files_under(ROOT / package):
            expected[str(Path(top) / path.relative_to(package))] = path
    for source, target in wheel["force-include"].items():
        for path in files_under(ROOT / source):
            expected[str(Path(target) / path.relative_to(source))] = path
    return expected


def check_wheel(wheel: Path, version: str) -> list[str]:
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        meta_name = f"semloco-{version}.dist-info/METADATA"
        if meta_name not in names:
            return [f"{wheel.name}: no {meta_name}"]
        metadata = Parser().parsestr(zf.read(meta_name).decode())
    problems = [
        f"{wheel.name}: lacks {inside} (from {source})"
        for inside, source in expected_in_wheel().items()
        if inside not in names
    ]
    if metadata["Version"] != version:
        problems.append(f"{wheel.name}: metadata version {metadata['Version']}, expected {version}")
    return problems


def check_sdist(sdist: Path, version: str) -> list[str]:
    top = f"semloco-{version}"
    with tarfile.open(sdist) as tf:
        names = set(tf.getnames())
    wanted = ["pyproject.toml", "README.md", *map(str, expected_in_wheel().values())]
    return [f"{sdist.name}: lacks {top}/{name}" for name in wanted if f"{top}/{name}" not in names]


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    dist = Path(argv[0])
    version = package_version()
    wheels = sorted(dist.glob("semloco-*.whl"))
    sdists = sorted(dist.glob("semloco-*.tar.gz"))
    names = [p.name for p in wheels + sdists]
    if [p.name for p in wheels] != [f"semloco-{version}-py3-none-any.whl"] or [p.name for p in sdists] != [
        f"semloco-{version}.tar.gz"
    ]:
        print(
            f"expected one wheel and one sdist of semloco {version} in {dist}, found {names}", file=sys.stderr
        )
        return 1
    problems = check_wheel(wheels[0], version) + check_sdist(sdists[0], version)
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        return 1
    print(f"dist ok: {', '.join(names)}, {len(expected_in_wheel())} files each (modules and data)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
