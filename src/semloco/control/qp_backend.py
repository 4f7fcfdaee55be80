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
"""

from __future__ import annotations

import functools
import os
import sys
import types
import warnings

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
