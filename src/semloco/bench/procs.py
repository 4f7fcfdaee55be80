"""Fresh benchmark worker processes, each with the same start.

A walking robot amplifies last-bit floating-point differences into a different fall, so a
benchmark run must compute the same bits wherever it runs. The main source of differences
between processes was the stance QP (ProxSuite's vector builds round by heap alignment; see
`semloco.control.qp_backend`, which removes it). On top of that, each run starts in a fresh
process (one run per process, ``spawn``) with a fixed ``PYTHONHASHSEED``, single-threaded
BLAS/OpenMP and, on Linux, address-space randomisation off for the children, so that a run
does not depend on what ran before it in the same worker or on how many workers there are.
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
