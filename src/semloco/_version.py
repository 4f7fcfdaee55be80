"""The package's version, written here once: the wheel's metadata reads it (``[tool.hatch.version]``
in pyproject.toml) and ``semloco.__version__`` imports it, so both agree in an installed package
and in a bare source tree on ``PYTHONPATH``."""

__version__ = "0.2.0"
