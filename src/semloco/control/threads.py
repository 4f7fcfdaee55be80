"""`OneThread`: the process's BLAS and OpenMP libraries on one thread, inside a ``with`` block.

A control tick's dense algebra is small (the stance QP's condensed cost is a ~120 × 70
product; ProxQP factorises matrices of that size): with many BLAS or OpenMP threads each call
spends more on waking and joining them than on the arithmetic, and how a threaded product is
split may change its last bits, so a tick runs on one thread. Only the tick does: `OneThread`
sets each library to one thread when the block starts and gives each back its own count when
it ends, so the rest of a process (a notebook's numpy or torch) keeps its settings.

The thread counts are read and set by direct calls to the libraries' C functions from a
compiled kernel: ~0.3 µs a block where every library is on one thread already, ~1 µs where
they are not (three libraries). Through ctypes the same calls cost 1–4 µs, several times more
inside a tick, whose other work has pushed ctypes out of the caches;
``threadpoolctl.threadpool_limits`` as a context manager costs ~2 ms, a cached
``ThreadpoolController.limit`` ~30 µs. Blocks nest: inside a block, another (or the same one)
costs nothing, so a loop of ticks held in one block pays once.

The libraries are found once, when a `OneThread` is made (`threadpoolctl`): ones loaded later
keep their own threads. A `LocomotionController` makes its own after the QP solver and the
compiled kernels' BLAS are loaded.
"""

from __future__ import annotations

import ctypes

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic
from threadpoolctl import ThreadpoolController

from semloco.jit import kernel


class OneThread:
    """Context manager: every BLAS and OpenMP library loaded now runs on one thread inside.

    Re-entrant: only the outermost block changes and restores the thread counts. OpenMP's
    thread count is the calling thread's; BLAS libraries have one count per process, so a
    block also limits BLAS calls of other threads while it runs.

    Examples
    --------
    >>> one_thread = OneThread()
    >>> with one_thread:
    ...     H = gamma.T @ gamma  # single-threaded; the process's setting is back afterwards
    """

    def __init__(self):
        # numba's compiled ``@`` calls scipy's BLAS: load it now so that it is found
        import scipy.linalg.cython_blas  # noqa: F401

        known, other = [], []
        for lib in ThreadpoolController().lib_controllers:
            if lib.user_api in ("blas", "openmp"):
                functions = _c_functions(lib)
                if functions is None:  # no C names known: threadpoolctl's own calls
                    other.append((lambda lib=lib: lib.get_num_threads() or 1, lib.set_num_threads))
                elif numba.config.DISABLE_JIT:  # the kernels' direct calls need compiling
                    other.append(functions)
                else:
                    known.append(functions)
        self._addresses = np.array(
            [[ctypes.cast(f, ctypes.c_void_p).value for f in pair] for pair in known], np.intp
        ).reshape(len(known), 2)
        self._saved = np.ones(len(known), np.int64)
        self._direct = bool(known)
        self._other = tuple(other)
        self._other_saved = [1] * len(other)
        self._depth = 0

    @property
    def num_libraries(self) -> int:
        """How many BLAS and OpenMP libraries a block limits."""
        return len(self._saved) + len(self._other)

    def __enter__(self) -> OneThread:
        self._depth += 1
        if self._depth == 1:
            if self._direct:
                _limit(self._addresses, self._saved)
            if self._other:
                self._limit_other()
        return self

    def __exit__(self, *exc_info) -> None:
        self._depth -= 1
        if self._depth == 0:
            if self._direct:
                _restore(self._addresses, self._saved)
            if self._other:
                self._restore_other()

    def _limit_other(self) -> None:
        for i, (get, set_) in enumerate(self._other):
            threads = self._other_saved[i] = get()
            if threads != 1:
                set_(1)

    def _restore_other(self) -> None:
        for (_, set_), threads in zip(self._other, self._other_saved, strict=True):
            if threads != 1:
                set_(threads)


def _c_functions(lib):
    """``lib``'s ``int get(void)`` and ``void set(int)`` thread-count functions (ctypes), where
    semloco knows their names; else None."""
    # threadpoolctl ≥ 3.2 names the loaded library `dynlib`; 3.1 kept it as `_dynlib`
    dynlib = getattr(lib, "dynlib", None) or getattr(lib, "_dynlib", None)
    if dynlib is None:
        return None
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
    return None


@intrinsic
def _call_get(typingctx, address):
    """``int f(void)`` at ``address``, as int64."""

    def codegen(context, builder, signature, args):
        function = builder.inttoptr(args[0], ir.FunctionType(ir.IntType(32), []).as_pointer())
        return builder.sext(builder.call(function, []), ir.IntType(64))

    return types.int64(types.intp), codegen


@intrinsic
def _call_set(typingctx, address, value):
    """``void f(int)`` at ``address``."""

    def codegen(context, builder, signature, args):
        function = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [ir.IntType(32)]).as_pointer())
        builder.call(function, [builder.trunc(args[1], ir.IntType(32))])
        return context.get_dummy_value()

    return types.void(types.intp, types.int64), codegen


@kernel
def _limit(addresses, saved) -> None:
    """Keep each library's thread count in ``saved`` and set those above one to one
    (``addresses``: rows of get, set function addresses)."""
    for i in range(addresses.shape[0]):
        threads = _call_get(addresses[i, 0])
        saved[i] = threads
        if threads != 1:
            _call_set(addresses[i, 1], 1)


@kernel
def _restore(addresses, saved) -> None:
    """Give each library its thread count from ``saved`` back."""
    for i in range(addresses.shape[0]):
        if saved[i] != 1:
            _call_set(addresses[i, 1], saved[i])
