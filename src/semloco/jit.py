"""The decorator of semloco's compiled kernels (numba, nopython mode, cached on disk).

A control tick is hundreds of operations on 3-vectors and 3 × 3 matrices; from Python each
costs ~1 µs of interpreter and numpy call overhead, many times the arithmetic. The kernels
that do this work are plain Python functions over floats and small arrays, compiled by numba
to machine code on first use and cached beside the sources (``__pycache__``), so later
processes load them in milliseconds.

Kernels keep Python's floating-point semantics: no fast-math (no reassociation, no fused
multiply-add), and division by zero raises ``ZeroDivisionError`` as on Python floats. With
``NUMBA_DISABLE_JIT=1`` every kernel runs as the plain Python it is written in (slow, and
handy in a debugger).

Handing values over costs more than the arithmetic of a small kernel, so the kernels follow
two conventions, measured on numba 0.61 (µs a call):

- **Named structures, passed as plain tuples.** A kernel that needs many arrays takes them
  as a few ``typing.NamedTuple`` structures (a stage's memory, its settings, a tick's
  values) and names them again on entry, ``pattern = ContactPattern(*pattern)``. Python
  passes the plain tuple of the fields, ``tuple(pattern)``, or keeps one made once for a
  structure whose arrays live as long as it does: numba takes a plain tuple as cheaply as
  the same values as separate arguments (~0.05 each), a NamedTuple itself ~1 more.
- **One returned array.** Each array a kernel returns costs ~0.6 to hand back, so a kernel
  writes into buffers its structure holds, or returns its results as the rows of one array
  (documented where it is made), which Python splits into views.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np


def kernel(fn: Callable) -> Callable:
    """Compile ``fn`` lazily as a numba nopython kernel, cached on disk."""
    return numba.njit(cache=True, nogil=True)(fn)


def as_array(name: str, value, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``shape`` (None: any length there).

    Kernels index without bounds checks, so public functions that hand user arrays to a
    kernel check them here first.

    Raises
    ------
    ValueError
        If the shape differs.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.flags.c_contiguous
        and value.shape == shape
    ):
        return value  # the usual case, checked at the cost of a few attribute reads
    array = np.ascontiguousarray(value, dtype=np.float64)
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape, strict=True)
    ):
        wanted = tuple("n" if want is None else want for want in shape)
        raise ValueError(f"{name} must have shape {wanted}, got {array.shape}")
    return array
