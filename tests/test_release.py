"""The release's facts: one version, written once, that the package, the CLI, the build and the
changelog agree on; the floors the deps job installs are pyproject.toml's."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import semloco

ROOT = Path(__file__).resolve().parents[1]


def test_semloco_version_prints_the_package_version(capsys):
    from semloco.cli import main

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out == f"semloco {semloco.__version__}\n"


def test_the_version_is_written_once_and_the_build_reads_it_from_there():
    from semloco._version import __version__

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in config["project"] and config["project"]["dynamic"] == ["version"]
    assert config["tool"]["hatch"]["version"]["path"] == "src/semloco/_version.py"
    assert semloco.__version__ == __version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", __version__)


def test_the_changelog_has_a_section_for_this_version():
    assert f"\n## [{semloco.__version__}] - " in (ROOT / "CHANGELOG.md").read_text()


def test_the_lowest_constraints_pin_each_floor_of_pyproject():
    out = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "lowest_constraints.py"),
            "--extras",
            "ray",
            "--pin",
            "torch==2.13.0",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    pins = dict(line.split("==") for line in out.splitlines() if not line.startswith("#"))
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    for requirement in [*config["dependencies"], *config["optional-dependencies"]["ray"]]:
        name, floor = re.match(r"([A-Za-z0-9_.-]+)(?:\[[^]]*\])?>=([^,;\s]+)", requirement).groups()
        assert pins[name] == ("2.13.0" if name == "torch" else floor), requirement
    assert "pytest" not in pins  # the dev extra was not asked for
