"""Exhaustive enumeration of a design space: the paper's baseline.

All 2^g genomes are decoded (in chunks, on the executor), invalid ones are counted by reason,
the valid ones are deduplicated by design key, and each unique design is evaluated once, its
representative being the smallest genome that decodes to it. Each design's topology key (its
isomorphism class alone, the paper's equality) is kept beside it, so the paper's counts stay
available (:attr:`UniqueDesigns.n_topologies`).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from grammar_evo.design.space import DesignSpace, as_genome, decode
from grammar_evo.search.executors import Executor, SerialExecutor, chunks


@dataclass(frozen=True)
class DecodedChunk:
    """Decoding results of consecutive genomes: (genome index, design key or None, reason,
    strips, topology key or None)."""

    rows: tuple[tuple[int, bytes | None, str | None, int, bytes | None], ...]


@dataclass(frozen=True)
class DecodeTask:
    """Decode a list of genome indices of a design space (picklable, for any executor)."""

    space: DesignSpace

    def __call__(self, indices: list[int]) -> DecodedChunk:
        rows = []
        for i in indices:
            design = decode(self.space, as_genome(i, self.space.n_genes))
            rows.append((i, design.key, design.reason, design.n_strips, design.topology))
        return DecodedChunk(tuple(rows))


@dataclass(frozen=True)
class EvaluateTask:
    """Decode one genome and evaluate its design: the raw ``(design, evaluation, seconds)``,
    an evaluator's error raised (picklable, for any executor). A search wraps it in
    :class:`~grammar_evo.search.records.RecordTask`, which turns both into a record."""

    space: DesignSpace
    evaluator: Any

    def __call__(self, index: int):
        design = decode(self.space, as_genome(index, self.space.n_genes))
        t0 = time.perf_counter()
        evaluation = self.evaluator.evaluate(design.mesh)
        return design, evaluation, time.perf_counter() - t0


@dataclass
class UniqueDesigns:
    """Designs found while decoding: design key → genome indices, → strips, → topology key,
    plus invalid counts by reason."""

    genomes: dict[bytes, list[int]] = field(default_factory=dict)
    strips: dict[bytes, int] = field(default_factory=dict)
    invalid: Counter = field(default_factory=Counter)
    topology: dict[bytes, bytes] = field(default_factory=dict)

    def add(self, chunk: DecodedChunk) -> None:
        for i, key, reason, n_strips, topology in chunk.rows:
            if key is None:
                self.invalid[reason] += 1
            else:
                self.genomes.setdefault(key, []).append(i)
                self.strips[key] = n_strips
                self.topology[key] = topology

    @property
    def n_topologies(self) -> int:
        """Distinct isomorphism classes among the designs (the paper's count of designs)."""
        return len(set(self.topology.values()))

    def representatives(self) -> list[tuple[bytes, int]]:
        """``(key, smallest genome index)`` of each design, by that index."""
        return sorted(((k, min(g)) for k, g in self.genomes.items()), key=lambda kv: kv[1])


def genome_indices(n_genes: int, start: int = 0) -> Iterator[int]:
    """Yield every genome index from ``start``, streamed (never held in memory)."""
    yield from range(start, 2**n_genes)


def decode_all(
    space: DesignSpace, executor: Executor | None = None, chunk_size: int = 64
) -> UniqueDesigns:
    """Decode every genome of ``space``; return the unique designs and invalid counts."""
    executor = executor or SerialExecutor()
    found = UniqueDesigns()
    task = DecodeTask(space)
    for batch in _batches(genome_indices(space.n_genes), chunk_size, 64):
        for _, chunk in executor.imap(task, batch):
            found.add(chunk)
    for genomes in found.genomes.values():
        genomes.sort()
    return found


def _batches(indices: Iterator[int], chunk_size: int, chunks_per_batch: int):
    """Group a stream of indices into batches of chunks, so memory stays bounded."""
    return chunks(chunks(indices, chunk_size), chunks_per_batch)


def evaluate_designs(
    space: DesignSpace, evaluator: Any, found: UniqueDesigns, executor: Executor | None = None
) -> list[tuple[Any, Any, float]]:
    """Evaluate each unique design once; return (design, evaluation, seconds) in genome order."""
    executor = executor or SerialExecutor()
    reps = found.representatives()
    return executor.map(EvaluateTask(space, evaluator), [i for _, i in reps])
