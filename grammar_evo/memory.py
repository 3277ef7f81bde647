"""How much memory a config's run needs at least, against what the machine has.

The estimate is a lower bound: the sizes a config sets (population, the surrogate's pool of
candidates, reference directions, evaluations kept, worker processes) times what one of each
was measured to hold (tracemalloc, pymoo 0.6.2, the toy problem). So a config is refused only
when its run cannot fit, never because the estimate guessed high.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from math import comb
from typing import TYPE_CHECKING

from grammar_evo.errors import ConfigError

if TYPE_CHECKING:
    from grammar_evo.config import ExperimentConfig

INDIVIDUAL_BYTES = 1_300
"""A pymoo ``Individual`` without its genes (measured: 1.38 KB)."""
DECODED_BYTES = 700
"""A memoised decoding, one per genome the run sees (measured: 0.78 KB)."""
RECORD_BYTES = 4_096
"""An evaluation the run's cache keeps (measured: 4 to 9 KB with the run's history)."""
WORKER_BYTES = 50 * 2**20
"""The pages of its own that a forked worker process holds once it has evaluated a design."""


@dataclass(frozen=True)
class Need:
    """One part of a run's memory: the config keys that set it, what it is, its bytes."""

    keys: str
    what: str
    bytes: int


def memory_needs(
    config: ExperimentConfig, n_genes: int | None = None, n_obj: int = 2
) -> tuple[Need, ...]:
    """Return the parts of the least memory a run of ``config`` holds at once.

    ``n_genes`` and ``n_obj`` are the problem's (None: not known yet, taken as one gene).
    """
    genes = "" if n_genes is None else f" of {n_genes} genes"
    n_genes = 1 if n_genes is None else n_genes
    a = config.algorithm
    # pymoo samples binary genes as float64 before thresholding them
    member = INDIVIDUAL_BYTES + 8 * n_genes
    w = "[algorithm]"
    needs = []
    if a.name == "surrogate":
        n = a.pool * a.pop_size
        # the model's row of terms (constant, bits, bit pairs; counts left out) in float64,
        # built as parts and stacked: twice
        terms = 1 + n_genes + n_genes * (n_genes - 1) // 2
        needs.append(
            Need(
                f"{w} pool = {a.pool} and pop_size = {a.pop_size}",
                f"{n} candidates{genes} screened a generation",
                n * (member + DECODED_BYTES + 16 * terms),
            )
        )
        first = a.n_initial or 4 * a.pop_size
        needs.append(
            Need(
                f"{w} n_initial = {first}",
                f"{first} random designs first",
                first * (member + DECODED_BYTES),
            )
        )
        first_gen, per_gen = first, a.pop_size
    elif a.name == "moead":
        dirs = _directions(a.ref_partitions, a.pop_size, n_obj)
        neighbours = min(a.n_neighbors, dirs)
        needs.append(
            Need(
                _directions_keys(a),
                f"{dirs} reference directions and sub-problems "
                f"of {n_obj} objectives, {neighbours} neighbours each",
                dirs * (member + 8 * n_obj + 8 * neighbours),
            )
        )
        first_gen = per_gen = dirs
    else:
        offspring = a.pop_size if a.name == "random" else (a.n_offsprings or a.pop_size)
        needs.append(
            Need(
                f"{w} pop_size = {a.pop_size}"
                + (f" and n_offsprings = {a.n_offsprings}" if a.n_offsprings else ""),
                f"{a.pop_size + offspring} population members{genes}",
                (a.pop_size + offspring) * (member + DECODED_BYTES),
            )
        )
        if a.name == "nsga3":
            dirs = _directions(a.ref_partitions, a.pop_size, n_obj)
            needs.append(
                Need(_directions_keys(a), f"{dirs} reference directions", dirs * 8 * n_obj)
            )
        first_gen, per_gen = a.pop_size, offspring
    needs += _evaluations(config, first_gen, per_gen, n_genes)
    e = config.executor
    if e.kind == "process":
        workers = e.workers or os.cpu_count() or 1
        needs.append(
            Need(
                f"[executor] workers = {workers}",
                f"{workers} worker processes",
                workers * WORKER_BYTES,
            )
        )
    return tuple(needs)


def _directions(partitions: int | None, pop_size: int, n_obj: int) -> int:
    # without partitions, the fewest giving pop_size directions: at least pop_size of them
    return pop_size if partitions is None else comb(partitions + n_obj - 1, n_obj - 1)


def _directions_keys(a) -> str:
    if a.ref_partitions is None:
        return f"[algorithm] pop_size = {a.pop_size}"
    return f"[algorithm] ref_partitions = {a.ref_partitions}"


def _evaluations(
    config: ExperimentConfig, first_gen: int, per_gen: int, n_genes: int
) -> list[Need]:
    """The evaluations kept, when the termination bounds their number (a wall time alone
    does not: the run's speed decides)."""
    t = config.termination
    bounds = []
    if t.unique_evaluations is not None:
        # checked after each generation, so the last one may go past the limit
        bounds.append(
            (
                t.unique_evaluations + per_gen,
                f"[termination] unique_evaluations = {t.unique_evaluations}",
            )
        )
    if t.generations is not None:
        bounds.append(
            (
                first_gen + (t.generations - 1) * per_gen,
                f"[termination] generations = {t.generations}",
            )
        )
    if not bounds:
        return []
    n, keys = min(bounds)
    n = min(n, 2**n_genes)
    return [Need(keys, f"{n} evaluations kept", n * (RECORD_BYTES + DECODED_BYTES))]


def physical_memory() -> int | None:
    """The machine's physical memory in bytes, or None where the system does not say."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def check_memory(config: ExperimentConfig, n_genes: int | None = None, n_obj: int = 2) -> int:
    """Return the least bytes a run of ``config`` needs (see :func:`memory_needs`).

    Raises
    ------
    ConfigError
        If that is more than the machine's physical memory; the message names the keys of the
        largest part and gives the estimate.
    """
    needs = memory_needs(config, n_genes, n_obj)
    total = sum(n.bytes for n in needs)
    available = physical_memory()
    if available is not None and total > available:
        top = max(needs, key=lambda n: n.bytes)
        raise ConfigError(
            f"{top.keys}: a run needs at least {_gib(total)} of memory ({top.what}: "
            f"{_gib(top.bytes)}), more than this machine's {_gib(available)}; lower them"
        )
    return total


def _gib(n: int) -> str:
    if n >= 2**80:  # past what a float divides well: a power of two says enough
        return f"about 2^{n.bit_length() - 1 - 30} GiB"
    return f"{n / 2**30:,.1f} GiB"
