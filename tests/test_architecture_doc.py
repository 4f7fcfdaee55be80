"""docs/architecture.md names only what exists: every `semloco.…` name is a module or an
attribute of one, every path a file or folder of the repository, and its layers are the
import contract of pyproject.toml (`[tool.importlinter]`)."""

from __future__ import annotations

import importlib
import importlib.util
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "architecture.md"

DOTTED = re.compile(r"\bsemloco(?:\.[A-Za-z_]\w*)+")
"""A dotted name under the package (a trailing full stop ends it)."""

CODE_SPAN = re.compile(r"`([^`\n]+)`")
PATH = re.compile(r"^(?:(?:src/)?semloco/[a-z]|(?:envs|assets|train|tests|tools|docs|benchmarks)/)[\w./-]*$")
"""A backquoted path: ``src/semloco/...``, ``semloco/...`` (under ``src/``), ``envs/...``, ...;
a file or a folder (a trailing ``/``), optionally ``tests/x.py::test_name``."""

ROOT_FILES = ("pyproject.toml", "Makefile", "README.md", "mkdocs.yml", "constraints.txt")


def _text() -> str:
    return PAGE.read_text(encoding="utf-8")


def _dotted_names(text: str) -> list[str]:
    return sorted(set(DOTTED.findall(text)))


def _paths(text: str) -> list[str]:
    spans = {s.strip() for s in CODE_SPAN.findall(text)}
    return sorted(s for s in spans if PATH.match(s.split("::")[0]))


def _resolve(dotted: str) -> None:
    """Import-free where it can be: the longest prefix that is a module is found with
    `importlib.util.find_spec` (which imports only the packages above it); only a name with
    attributes after its module imports that module and looks them up."""
    parts = dotted.split(".")
    module, rest = parts[0], parts[1:]
    assert importlib.util.find_spec(module) is not None
    while rest:
        if importlib.util.find_spec(module).submodule_search_locations is None:
            break  # a plain module: what follows are its attributes
        candidate = f"{module}.{rest[0]}"
        if importlib.util.find_spec(candidate) is None:
            break
        module, rest = candidate, rest[1:]
    obj = importlib.import_module(module) if rest else None
    for k, name in enumerate(rest):
        where = ".".join([module, *rest[:k]])
        assert hasattr(obj, name), f"`{dotted}`: {where} has no attribute {name!r}"
        obj = getattr(obj, name)


def test_the_page_names_modules_and_paths():
    text = _text()
    assert len(_dotted_names(text)) >= 20 and len(_paths(text)) >= 10  # the parser finds them


@pytest.mark.parametrize("dotted", _dotted_names(_text()))
def test_every_semloco_name_exists(dotted):
    _resolve(dotted)


@pytest.mark.parametrize("path", _paths(_text()))
def test_every_path_exists(path):
    file, _, test = path.partition("::")
    where = ROOT / "src" / file if file.startswith("semloco/") else ROOT / file
    assert where.exists(), f"`{path}`: no {where.relative_to(ROOT)}"
    if file.endswith("/"):
        assert where.is_dir(), f"`{path}` is not a folder"
    if test:
        assert re.search(rf"^\s*def {re.escape(test)}\(", where.read_text(), re.M), f"no {test} in {file}"


def test_root_files_it_names_exist():
    text = _text()
    named = [f for f in ROOT_FILES if f"`{f}`" in text]
    missing = [f for f in named if not (ROOT / f).exists()]
    assert not missing, missing


def _page_layers(text: str) -> list[list[str]]:
    """The layers of the page's first code block: each line that starts with ``semloco.``,
    up to two spaces (its description follows), names joined by ``|`` and abbreviated after
    the first (``semloco.a | .b`` is ``semloco.a``, ``semloco.b``)."""
    block = text.split("```", 2)[1]
    layers = []
    for line in block.splitlines():
        if line.startswith("semloco."):
            names = [n.strip() for n in re.split(r"\s{2,}", line)[0].split("|")]
            layers.append([f"semloco{n}" if n.startswith(".") else n for n in names])
    return layers


def test_the_layers_are_the_import_contract():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contract = next(c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers")
    expected = [[name.strip() for name in layer.split("|")] for layer in contract["layers"]]
    assert _page_layers(_text()) == expected
