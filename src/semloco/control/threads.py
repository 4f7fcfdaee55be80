"""`OneThread`: the process's BLAS and OpenMP libraries on one thread, inside a ``with`` block.

A control tick's dense algebra is small (the stance QP's condensed cost is a ~120 × 70
product; ProxQP factorises matrices of that size): with several BLAS or OpenMP threads each
call spends more on waking and joining them than on the arithmetic (~20× slower), and how a
threaded product is split may change its last bits, so a tick runs on one thread. Only the
tick does: `OneThread` sets each library to one thread when the block starts and gives each
back its own count when it ends, so the rest of a process (a notebook's numpy or torch) keeps
its settings. Entering and leaving costs ~1 µs where the libraries are already on one thread
and ~3 µs where they are not (three libraries; ``threadpoolctl.threadpool_limits`` as a
context manager costs ~2 ms, a cached ``ThreadpoolController.limit`` ~30 µs).

The libraries are found once, when a `OneThread` is made (`threadpoolctl`): ones loaded later
keep their own threads. A `LocomotionController` makes its own after the QP solver and the
compiled kernels' BLAS are loaded.
"""

from __future__ import annotations

from collections.abc import Callable

from threadpoolctl import ThreadpoolController

ThreadCount = tuple[Callable[[], int], Callable[[int], object]]
"""A library's thread-count getter and setter."""


class OneThread:
    """Context manager: every BLAS and OpenMP library loaded now runs on one thread inside.

    Not re-entrant (one per user, e.g. one per controller). OpenMP's thread count is the
    calling thread's; BLAS libraries have one count per process, so a block also limits BLAS
    calls of other threads while it runs.

    Examples
    --------
    >>> one_thread = OneThread()
    >>> with one_thread:
    ...     H = gamma.T @ gamma  # single-threaded; the process's setting is back afterwards
    """

    def __init__(self):
        # numba's compiled ``@`` calls scipy's BLAS: load it now so that it is found
        import scipy.linalg.cython_blas  # noqa: F401

        counts = [
            _thread_count(lib)
            for lib in ThreadpoolController().lib_controllers
            if lib.user_api in ("blas", "openmp")
        ]
        self._getters = tuple(get for get, _ in counts)
        self._setters = tuple(set_ for _, set_ in counts)
        self._ones = (1,) * len(counts)
        self._saved = self._ones

    @property
    def num_libraries(self) -> int:
        """How many BLAS and OpenMP libraries a block limits."""
        return len(self._getters)

    def __enter__(self) -> OneThread:
        self._saved = saved = tuple([get() for get in self._getters])
        if saved != self._ones:  # else nothing to change: the common case, ~1 µs
            for set_, threads in zip(self._setters, saved, strict=True):
                if threads != 1:
                    set_(1)
        return self

    def __exit__(self, *exc_info) -> None:
        saved = self._saved
        if saved != self._ones:
            for set_, threads in zip(self._setters, saved, strict=True):
                if threads != 1:
                    set_(threads)


def _thread_count(lib) -> ThreadCount:
    """``lib``'s thread-count functions: its own C functions where semloco knows their names
    (~0.3 µs a call), else threadpoolctl's (~1.3 µs)."""
    dynlib = lib.dynlib
    if lib.internal_api == "openmp":
        return dynlib.omp_get_max_threads, dynlib.omp_set_num_threads
    if lib.internal_api == "openblas" and getattr(lib, "threading_layer", None) == "pthreads":
        # OpenBLAS builds prefix or suffix their symbols (scipy's: scipy_openblas_..., 64_)
        for prefix in ("", "scipy_"):
            for suffix in ("", "64_", "_64"):
                get = getattr(dynlib, f"{prefix}openblas_get_num_threads{suffix}", None)
                set_ = getattr(dynlib, f"{prefix}openblas_set_num_threads{suffix}", None)
                if get is not None and set_ is not None:
                    return get, set_
    return (lambda: lib.get_num_threads() or 1), lib.set_num_threads  # None: it cannot tell
