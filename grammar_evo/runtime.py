"""Settings of a process that runs many evaluations: the CLI, worker processes, benchmarks.

These are process-wide, so the library never applies them on import; the places that own a
process (:func:`grammar_evo.cli.main`, the executors' workers, the benchmark scripts) call
:func:`keep_freed_memory` once. (The BLAS thread count, which must be set before numpy loads,
is the exception: see :mod:`grammar_evo`.)
"""

from __future__ import annotations

import ctypes
import ctypes.util

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 64 << 20
"""Blocks below this size come from the heap instead of their own memory map (bytes)."""
TRIM_THRESHOLD = 512 << 20
"""Free memory the heap may keep at its top before giving it back (bytes)."""

_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Have glibc's allocator keep freed memory for reuse instead of returning it to the OS.

    An evaluation allocates and frees some 15 MB of arrays. By default glibc maps large blocks
    afresh and unmaps them when freed, so every first touch of their pages faults: about 4000
    page faults per pillow evaluation, which cost 10 % of its time on the 2-core benchmark
    machines. With the thresholds raised the heap keeps its high-water mark (a worker's peak
    memory) and reuses it. Idempotent.

    Returns
    -------
    bool
        True if the settings are in force, False where the C library is not glibc.
    """
    global _applied
    if _applied is None:
        _applied = False
        name = ctypes.util.find_library("c")
        try:
            libc = ctypes.CDLL(name or "libc.so.6")
            mallopt = libc.mallopt
        except (OSError, AttributeError):
            return False
        mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
        mallopt.restype = ctypes.c_int
        _applied = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
                        and mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    return _applied


def tuned_call(fn, item):
    """``fn(item)`` in a process tuned by :func:`keep_freed_memory` (for remote workers)."""
    keep_freed_memory()
    return fn(item)
