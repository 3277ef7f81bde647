"""Exhaustive enumeration of a design space: the paper's baseline.

All 2^g genomes are decoded (in chunks, on the executor), invalid ones are counted by reason,
the valid ones are deduplicated by design key, and each unique design is evaluated once, its
representative being the smallest genome that decodes to it. Each design's topology key (its
isomorphism class alone, the paper's equality) is kept beside it, so the paper's counts stay
available (:attr:`UniqueDesigns.n_topologies`).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from grammar_evo.design.space import DesignSpace, as_genome, decode
from grammar_evo.errors import ConfigError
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
    space: DesignSpace,
    executor: Executor | None = None,
    chunk_size: int = 64,
    checkpoint: Path | None = None,
) -> UniqueDesigns:
    """Decode every genome of ``space``; return the unique designs and invalid counts.

    With ``checkpoint``, each batch of decoded genomes is appended to that file
    (:class:`DecodeCheckpoint`) and the genomes it already holds are not decoded again: an
    interrupted enumeration resumes its decoding where it stopped.

    Raises
    ------
    ConfigError
        If ``checkpoint`` holds the decoding of another design space.
    """
    executor = executor or SerialExecutor()
    found = UniqueDesigns()
    task = DecodeTask(space)
    log = None if checkpoint is None else DecodeCheckpoint(checkpoint, space)
    start = 0 if log is None else log.replay(found)
    for batch in _batches(genome_indices(space.n_genes, start), chunk_size, 64):
        rows = []
        for _, chunk in executor.imap(task, batch):
            found.add(chunk)
            rows += chunk.rows
        if log is not None:
            log.append(batch[-1][-1] + 1, rows)
    for genomes in found.genomes.values():
        genomes.sort()
    return found


class DecodeCheckpoint:
    """The decoding of a design space's genomes so far, appended to a file batch by batch.

    The file is a pickle stream: a header naming the space (its genes and a digest of its
    supermesh and groups), then one frame per batch of consecutive genomes, holding the
    index after its last genome, the design keys first seen in it (each stored once) and its
    rows. A frame cut short by an interruption is dropped, and decoding resumes after the
    last whole frame.
    """

    _MAGIC = "grammar_evo decode checkpoint 1"

    def __init__(self, path: Path, space: DesignSpace):
        self.path = Path(path)
        faces = repr((space.supermesh.faces, space.groups)).encode()
        self.header = (self._MAGIC, space.n_genes, hashlib.blake2b(faces).hexdigest())
        self.ids: dict[bytes, int] = {}

    def replay(self, found: UniqueDesigns) -> int:
        """Add the decoded rows of the file to ``found`` (creating the file if it does not
        exist); return the index of the first genome left to decode.

        Raises
        ------
        ConfigError
            If the file is the checkpoint of another design space or no checkpoint.
        """
        if not self.path.exists() or self.path.stat().st_size == 0:
            with open(self.path, "wb") as f:
                pickle.dump(self.header, f)
            return 0
        keys: list[tuple[bytes, bytes]] = []
        start = 0
        with open(self.path, "rb") as f:
            try:
                header = pickle.load(f)
            except (EOFError, pickle.UnpicklingError) as err:
                raise ConfigError(f"{self.path} is no decode checkpoint: {err}") from err
            if header != self.header:
                raise ConfigError(
                    f"{self.path} holds the decoding of another design space ({header[1:]}, "
                    f"this one is {self.header[1:]}): remove it to decode afresh"
                )
            good = f.tell()
            while True:
                try:
                    stop, new_keys, rows = pickle.load(f)
                except (EOFError, pickle.UnpicklingError, ValueError):
                    break  # the end, or a frame cut short
                keys += new_keys
                found.add(
                    DecodedChunk(
                        tuple(
                            (i, None, reason, n, None)
                            if k < 0
                            else (i, keys[k][0], reason, n, keys[k][1])
                            for i, k, reason, n in rows
                        )
                    )
                )
                start, good = stop, f.tell()
        with open(self.path, "r+b") as f:
            f.truncate(good)
        self.ids = {key: i for i, (key, _) in enumerate(keys)}
        return start

    def append(self, stop: int, rows) -> None:
        """Append a frame: every genome before ``stop`` is decoded, ``rows`` those of the
        batch (as :class:`DecodedChunk` rows)."""
        new_keys = []
        compact = []
        for i, key, reason, n_strips, topology in rows:
            if key is None:
                compact.append((i, -1, reason, n_strips))
                continue
            k = self.ids.get(key)
            if k is None:
                k = self.ids[key] = len(self.ids)
                new_keys.append((key, topology))
            compact.append((i, k, None, n_strips))
        with open(self.path, "ab") as f:
            pickle.dump((stop, new_keys, compact), f)
            f.flush()
            os.fsync(f.fileno())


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
