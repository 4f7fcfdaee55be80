"""Fresh benchmark worker processes with the known sources of run-to-run variation removed.

A walking robot amplifies last-bit floating-point differences. Each benchmark run therefore
starts in a fresh process (one run per process) with address-space randomisation off (Linux
``personality(ADDR_NO_RANDOMIZE)``, inherited by the children only; SIMD reductions round by
operand alignment), a fixed ``PYTHONHASHSEED`` and single-threaded BLAS/OpenMP. Runs without
falls then agree between serial and parallel execution in our checks; runs with falls can
still differ (a residual nondeterminism not yet traced), so compare those by their statistics.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import sys
from concurrent.futures import ProcessPoolExecutor

ADDR_NO_RANDOMIZE = 0x0040000


@contextlib.contextmanager
def _reproducible_exec():
    fixed = {
        "PYTHONHASHSEED": "0",
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    saved = {k: os.environ.get(k) for k in fixed}
    os.environ.update(fixed)
    libc, old = None, None
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            old = libc.personality(0xFFFFFFFF)
            if old == -1 or libc.personality(old | ADDR_NO_RANDOMIZE) == -1:
                libc = None
        except (OSError, AttributeError):
            libc = None
    try:
        yield
    finally:
        if libc is not None:
            libc.personality(old)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def reproducible_pool(workers: int):
    """A ``ProcessPoolExecutor`` of ``workers`` fresh, reproducible processes (one task each)."""
    with (
        _reproducible_exec(),
        ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), max_tasks_per_child=1) as pool,
    ):
        yield pool
