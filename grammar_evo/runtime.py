"""Settings of a process that runs many evaluations: the CLI, worker processes, benchmarks.

These are process-wide, so the library never applies them on import; the places that own a
process (:func:`grammar_evo.cli.main`, the executors' workers, the benchmark scripts) call
:func:`keep_freed_memory` and :func:`single_blas_thread` once, and worker processes call
:func:`end_with_parent`.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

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
        _applied = bool(
            mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
            and mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
        )
    return _applied


_single_thread = False


def single_blas_thread() -> None:
    """Hold the BLAS (and OpenMP) libraries of this process to one thread.

    The evaluators factorise many small banded systems, which run many times faster on one
    BLAS thread than on several fighting for the cores (8 to 16 times in bench_evaluators on
    the 2-core benchmark machines); parallelism comes from worker processes instead. numpy
    and scipy each load their own BLAS, so both are imported first: the limit reaches only
    the libraries loaded when it is set. Idempotent.
    """
    global _single_thread
    if not _single_thread:
        import numpy  # noqa: F401 - loads numpy's BLAS
        import scipy.linalg  # noqa: F401 - loads scipy's BLAS
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1)
        _single_thread = True


_controller = None


def one_blas_thread():
    """A context in which this thread's BLAS calls run on one thread, restored on exit.

    Evaluations use it so that a library user gets the evaluators' speed without calling
    :func:`single_blas_thread` and without a process-wide change. The controller is made on
    first use (it sees only the BLAS libraries loaded by then: numpy's and scipy's are loaded
    first); entering the context costs about 0.1 ms, against 15 to 40 ms per evaluation.
    """
    global _controller
    if _controller is None:
        import numpy  # noqa: F401 - loads numpy's BLAS
        import scipy.linalg  # noqa: F401 - loads scipy's BLAS
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")


def tuned_call(fn, item):
    """``fn(item)`` in a process tuned by :func:`keep_freed_memory` and
    :func:`single_blas_thread` (for remote workers, which may join a cluster at any time)."""
    keep_freed_memory()
    single_blas_thread()
    return fn(item)


_PR_SET_PDEATHSIG = 1
WATCH_INTERVAL = 0.5
"""How often a worker checks that its parent is alive where the kernel cannot tell it (s)."""


def end_with_parent(parent: int | None = None, *, kernel_signal: bool = True) -> None:
    """Make this process end soon after its parent process ends, however the parent ends.

    A daemon thread exits the process within :data:`WATCH_INTERVAL` of the parent's end (when
    this process is handed to another parent); on Linux the kernel also kills it at once
    (``PR_SET_PDEATHSIG``). The kernel sends that signal when the *thread* that started this
    process ends, so pass ``kernel_signal=False`` when that thread may end before its process.

    Parameters
    ----------
    parent
        The pid of the parent this process must outlive no longer (default: the current
        parent). If the parent is already gone, the process exits at once.
    kernel_signal
        Whether to ask the Linux kernel for the signal as well.
    """
    if parent is None:
        parent = os.getppid()
    if kernel_signal and sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass  # the watchdog still ends the process
    # the parent may have ended before the signal was asked for
    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(target=_watch, args=(parent,), name="end-with-parent", daemon=True).start()


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(WATCH_INTERVAL)
    os._exit(1)
