"""Give the C heap's free pages back to the OS while a policy runs in a simulation loop.

Measured on glibc: CPU inference on one camera frame every skill period, interleaved with
MuJoCo physics and rendering in the same process, grows the resident memory by about
1 GB per minute with some heap layouts (the trail benchmark's Gait-Only run reached 7 GB;
Python's own allocations stayed flat under ``tracemalloc``). Neither the inference nor the
simulation grows alone, and a fixed mmap threshold or a periodic ``malloc_trim`` stops it.
glibc raises its mmap threshold after torch frees its large activation buffers, so later
ones come from the main heap, where the simulation's allocations interleave with them and
the freed space is not returned. ``malloc_trim(0)`` every 25 frames (~8 s of walking) keeps
the resident size flat (the 100 s walk that grew 0.75 → 1.76 GB stays at ~0.7 GB); one trim
takes ~1.2 ms against a ~260 ms env step. Pinning the mmap threshold instead
(``MALLOC_MMAP_THRESHOLD_``) also works but made every inference pay for fresh pages.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys


class HeapTrimmer:
    """Calls glibc's ``malloc_trim(0)`` every ``every`` calls of `tick` (a no-op elsewhere)."""

    def __init__(self, every: int = 25):
        if every < 1:
            raise ValueError(f"every must be ≥ 1, got {every}")
        self.every = every
        self.calls = 0

    @property
    def active(self) -> bool:
        """Whether this platform has ``malloc_trim`` (glibc)."""
        return _malloc_trim() is not None

    def tick(self) -> None:
        self.calls += 1
        if self.calls % self.every == 0 and (trim := _malloc_trim()) is not None:
            trim(0)


@functools.cache  # a lookup, not state: the C library does not change while we run
def _malloc_trim():
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return None
    trim = getattr(libc, "malloc_trim", None)  # glibc only (not musl)
    if trim is not None:
        trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
    return trim
