"""Fresh, reproducible benchmark worker processes.

A walking robot amplifies last-bit differences, and numpy's and Eigen's SIMD reductions round
the last bit by the memory alignment of their operands, which address-space randomisation
changes from process to process. Benchmark runs therefore each start in a fresh process with
randomisation off (Linux ``personality(ADDR_NO_RANDOMIZE)``, inherited by the children only),
a fixed ``PYTHONHASHSEED`` and single-threaded BLAS/OpenMP. That makes runs without falls
repeat exactly serially and in parallel; runs with falls can still differ (a residual
nondeterminism we have not traced), in their counts as in any physical repeat.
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
