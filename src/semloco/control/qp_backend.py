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
"""

from __future__ import annotations

import os
import sys
import types
import warnings

SIMD_ENV = "SEMLOCO_PROXSUITE_SIMD"


def load_reproducible_proxsuite() -> str:
    """Import ProxSuite, preferring its baseline build; returns the loaded build's name.

    Must run before anything else imports ``proxsuite`` (``qpsolvers`` does, on import). If
    ProxSuite is already loaded with a vector build, that build stays and a warning says
    that results may then differ in the last bit between processes.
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
            f"proxsuite was imported before semloco and runs its {name} build: stance-QP results "
            "may differ in the last bit between processes (import semloco first for "
            "bit-reproducible benchmark runs)",
            RuntimeWarning,
            stacklevel=2,
        )
    return name


def _build_name(module) -> str:
    sub = getattr(module, "_submodule", None)
    return getattr(sub, "__name__", "proxsuite").rpartition(".")[2]
