"""Which ProxSuite build the stance QP runs on, chosen for bit-reproducible solves.

ProxSuite's wheels hold three builds of the same solver (baseline SSE2, AVX2, AVX-512) and its
``import`` picks the widest one the CPU has. The wide builds round differently with the
alignment of their heap work arrays: the same QP, solved in two processes whose heaps differ
by a few small allocations, gives answers that differ in the last bit (measured: 3 distinct
results over 6 heap layouts on AVX-512; the baseline build gave one). A walking robot turns
last-bit differences into a different fall a few hundred metres later, so a benchmark run
would not repeat from one process to the next. The baseline build uses 16-byte vectors, the
alignment every allocation already has, and is only ~8 % slower on this QP
(``semloco bench perf``), so semloco loads it unless ``SEMLOCO_PROXSUITE_SIMD=1``.

Nothing is loaded on import: `select_qp_backend` makes the choice, once per process. A
`LocomotionController` calls it when it is built and `ConvexMpc` before its first solve, so
the chosen build is loaded before any QP is solved; call it yourself to choose earlier.

`DenseProxQp` solves the stance QP on that build, on QP objects kept alive across ticks
(``MpcConfig(solver="proxqp")``, `semloco.control.qp_solvers`).
"""

from __future__ import annotations

import functools
import os
import sys
import types
import warnings

import numpy as np

SIMD_ENV = "SEMLOCO_PROXSUITE_SIMD"


@functools.cache
def select_qp_backend() -> str:
    """Load the ProxSuite build the stance QP runs on, then qpsolvers; returns the build's name.

    The first call chooses (`load_reproducible_proxsuite`: the baseline build, or the widest
    one the CPU runs under ``SEMLOCO_PROXSUITE_SIMD=1``); later calls return that choice.

    Returns
    -------
    The loaded build's module name, e.g. ``"proxsuite_pywrap"`` (baseline) or
    ``"proxsuite_pywrap_avx512"``.
    """
    build = load_reproducible_proxsuite()
    import qpsolvers  # noqa: F401  (after ProxSuite: importing qpsolvers imports proxsuite)

    return build


def qpsolvers_module() -> types.ModuleType:
    """The ``qpsolvers`` module, imported after the chosen ProxSuite build (`select_qp_backend`)."""
    select_qp_backend()
    import qpsolvers

    return qpsolvers


def load_reproducible_proxsuite() -> str:
    """Import ProxSuite, preferring its baseline build; returns the loaded build's name.

    Must run before anything else imports ``proxsuite`` (``qpsolvers`` does, on import);
    `select_qp_backend` calls it once. If ProxSuite is already loaded with a vector build,
    that build stays and a warning says that results may then differ in the last bit between
    processes.
    """
    simd_wanted = os.environ.get(SIMD_ENV, "0") not in ("", "0")
    loaded = sys.modules.get("proxsuite")
    if loaded is None:
        if simd_wanted:
            import proxsuite

            return _build_name(proxsuite)
        # ProxSuite asks ``proxsuite.instructionset`` which builds the CPU can run; answering
        # "none" for the duration of the import makes it take the baseline build
        key = "proxsuite.instructionset"
        stub = types.ModuleType(key)
        stub.has_AVX512F = stub.has_AVX2 = lambda: False
        saved = sys.modules.get(key)
        sys.modules[key] = stub
        try:
            import proxsuite
        finally:
            if saved is None:
                sys.modules.pop(key, None)
            else:
                sys.modules[key] = saved
            if getattr(sys.modules.get("proxsuite"), "instructionset", None) is stub:
                del sys.modules["proxsuite"].instructionset
        return _build_name(proxsuite)
    name = _build_name(loaded)
    if name.endswith(("_avx2", "_avx512")) and not simd_wanted:
        warnings.warn(
            f"proxsuite was imported before semloco chose its build and runs its {name} build: "
            "stance-QP results may differ in the last bit between processes (call "
            "semloco.control.qp_backend.select_qp_backend() before importing proxsuite or "
            "qpsolvers for bit-reproducible benchmark runs)",
            RuntimeWarning,
            stacklevel=2,
        )
    return name


def _build_name(module) -> str:
    sub = getattr(module, "_submodule", None)
    return getattr(sub, "__name__", "proxsuite").rpartition(".")[2]


class DenseProxQp:
    """ProxQP's dense solver for ``min ½ xᵀHx + gᵀx  s.t.  Cx ≤ u``, one live QP object per size.

    A solve runs the steps, settings and defaults of ``qpsolvers.solve_problem(Problem(H, g,
    C, u), solver="proxqp", backend="dense", ...)`` (ProxSuite's one-shot ``dense.solve``):
    primal-dual LDLT backend, no equality rows, ``−∞`` lower bounds, ``eps_rel`` 0, the
    equality-constrained initial guess unless a warm start is given. It gives the same
    solution, bit for bit, without building a fresh problem (its ~1 MB of work arrays) and
    qpsolvers' conversions each call: the first solve of a size initialises that size's object
    with ``C`` and ``u``, later ones update ``H`` and ``g`` in place while the same ``C`` and
    ``u`` array objects come back (do not change them in place; pass new arrays instead). The
    objects run on the build `select_qp_backend` chooses.

    Parameters
    ----------
    eps_abs : ProxQP's absolute tolerance.
    compute_preconditioner : let ProxQP equilibrate each problem first.
    """

    def __init__(self, eps_abs: float, compute_preconditioner: bool = False):
        self.eps_abs = eps_abs
        self.compute_preconditioner = compute_preconditioner
        self._qps: dict[tuple[int, int], tuple[object, np.ndarray, np.ndarray]] = {}
        self._solved = self._cold_guess = self._last = None

    @property
    def iterations(self) -> int:
        """ProxQP's iterations in the last solve."""
        return 0 if self._last is None else int(self._last.results.info.iter)

    def _new_qp(self, n: int, m: int):
        select_qp_backend()  # the chosen build is loaded before proxsuite is imported
        from proxsuite import proxqp

        dense = proxqp.dense
        qp = dense.QP(n, 0, m, False, dense_backend=dense.DenseBackend.PrimalDualLDLT)
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        self._solved = proxqp.QPSolverOutput.PROXQP_SOLVED
        self._cold_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        return qp

    def solve(
        self,
        H: np.ndarray,
        g: np.ndarray,
        C: np.ndarray,
        u: np.ndarray,
        x_init: np.ndarray | None = None,
        z_init: np.ndarray | None = None,
    ) -> tuple[bool, np.ndarray, np.ndarray]:
        """Solve one QP, warm-started from ``x_init`` and ``z_init`` (both or neither).

        Returns
        -------
        Whether ProxQP reported it solved, and the primal and inequality-dual solutions
        (copies: the next solve overwrites ProxSuite's own).
        """
        size = g.shape[0], u.shape[0]
        qp, C_set, u_set = self._qps.get(size) or (self._new_qp(*size), None, None)
        precondition = self.compute_preconditioner
        if C is C_set and u is u_set:
            qp.update(H, g, None, None, None, None, None, precondition, None, None, None, 0.0)
        else:
            lower = np.full(size[1], -np.inf)
            qp.init(H, g, None, None, C, lower, u, precondition, None, None, None, 0.0)
            self._qps[size] = qp, C, u
        if x_init is None:
            qp.settings.initial_guess = self._cold_guess  # a warm start switches it to WARM_START
            qp.solve()
        else:
            qp.solve(x_init, None, z_init)
        self._last = qp
        results = qp.results
        return results.info.status == self._solved, results.x.copy(), results.z.copy()
