"""Where a result came from: the software, the machine, the command and the settings.

Every report a benchmark writes carries a ``"provenance"`` object (`provenance`): semloco's
version and the commit of its source tree (with whether it held uncommitted changes), the
versions of Python, numpy, scipy, MuJoCo and torch, the machine, the command line and the time
it was written, and the benchmark's own settings that change its numbers (the trail's physics
digest, the catalogue digest, the robot profile, the controller settings digest, the steering;
`semloco.bench.compare` compares results by them). Readers of older reports find no such key
and go on.
"""

from __future__ import annotations

import datetime
import os
import platform
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGES = ("numpy", "scipy", "mujoco", "torch", "gymnasium")
"""The packages whose versions a result names (beside Python's and semloco's)."""


def source_commit(root: Path | None = None) -> tuple[str, bool | None]:
    """The git commit of the tree semloco runs from and whether it had uncommitted changes;
    ``("", None)`` for an installed copy outside a checkout (or without git)."""
    root = root or Path(__file__).resolve().parents[3]
    if not (root / ".git").exists():
        return "", None
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "", None
    return commit, bool(status.strip())


def package_versions() -> dict[str, str | None]:
    """Python's version and each of `PACKAGES`' (None: not installed)."""
    versions: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def machine() -> dict[str, Any]:
    """The host: its name, operating system, architecture and CPU count."""
    return {
        "node": platform.node(),
        "system": f"{platform.system()} {platform.release()}",
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }


def provenance(settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """A result's provenance (see the module docstring); ``settings``: the benchmark's own."""
    from semloco import __version__

    commit, dirty = source_commit()
    return {
        "semloco_version": __version__,
        "commit": commit,
        "uncommitted_changes": dirty,
        "versions": package_versions(),
        "machine": machine(),
        "command": shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv and sys.argv[0] else "",
        "written_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "settings": dict(settings or {}),
    }
