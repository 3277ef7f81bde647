"""Helpers shared by the benchmark scripts: process settings, median timing and target ratios."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

from grammar_evo.runtime import keep_freed_memory, single_blas_thread

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
EXAMPLES = SHARED / "data" / "compas_examples"


def tune_process(allocator: bool = True) -> bool:
    """Tune this process as the CLI and the search workers are: BLAS on one thread and, unless
    ``allocator`` is False, freed memory kept in the heap; return whether the latter holds."""
    single_blas_thread()
    return allocator and keep_freed_memory()


def median_seconds(fn: Callable[[], object], repeats: int = 50, warmup: int = 3) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls, after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def report(label: str, seconds: float, target: float | None = None) -> str:
    """One line: the median in ms and, with a target, the ratio to it (≤ 1 meets it)."""
    line = f"{label:<48s} {seconds * 1e3:9.3f} ms"
    if target is not None:
        verdict = "ok" if seconds <= target else "MISSED"
        line += f"   target {target * 1e3:.2f} ms, ratio {seconds / target:5.2f} {verdict}"
    return line
