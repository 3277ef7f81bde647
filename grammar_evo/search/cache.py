"""The evaluation cache of a run: every unique design is evaluated once.

The driver decodes genomes (memoised per genome), groups them by design key and sends one
representative genome of each design not yet in the cache to the executor; each record is
handed to a callback as it completes (the store commits it), so a killed run loses only the
evaluations in flight.

Besides the cache (which may be pre-filled, e.g. from a stored run being resumed), the run's
own history is kept apart — which genomes and designs this run has evaluated, and in which
generation — because that, not the cache, decides duplicates and termination: a resumed run
must make the same decisions as the run it continues.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import Genome, decode, genome_index
from grammar_evo.evaluators.descriptors import mesh_features
from grammar_evo.search.executors import Executor, SerialExecutor
from grammar_evo.search.records import Record, RecordTask

Identity = bytes | tuple[str, str]


@dataclass(frozen=True)
class Decoded:
    """What the driver keeps of a decoded genome: its design key, or why it has none."""

    key: bytes | None
    reason: str | None
    n_strips: int = 0
    features: tuple[int, ...] = ()
    """Cheap descriptors of the decoded design (the evaluator's ``descriptors``, else
    :func:`grammar_evo.evaluators.descriptors.mesh_features`), empty without a design."""


class Evaluations:
    """Decoding memo, evaluation cache and run history of one search.

    Parameters
    ----------
    problem : DesignProblem
    executor : Executor, optional
        Where evaluations run (default: in this process).
    cache : mapping of bytes to Record, optional
        Evaluations known beforehand (they are reused, never recomputed).
    on_record : callable, optional
        ``on_record(record, generation)`` is called for each new evaluation as it completes.
    """

    def __init__(
        self,
        problem: DesignProblem,
        executor: Executor | None = None,
        cache: Mapping[bytes, Record] | None = None,
        on_record: Callable[[Record, int], None] | None = None,
    ):
        self.problem = problem
        self.executor = executor or SerialExecutor()
        self.cache: dict[bytes, Record] = dict(cache or {})
        self.on_record = on_record
        self.task = RecordTask(problem.space, problem.evaluator, tuple(problem.objectives))
        self._decoded: dict[Genome, Decoded] = {}
        # evaluators that know their pipeline describe designs better than bare counts
        self._describe = getattr(problem.evaluator, "descriptors", mesh_features)
        self.run_genomes: dict[Genome, int] = {}
        self.run_designs: dict[bytes, int] = {}
        self.run_reasons: dict[str, int] = {}
        self._preloaded = frozenset(self.cache)
        self.n_calls = 0

    def __deepcopy__(self, memo) -> Evaluations:
        # pymoo deep-copies algorithms (minimize, save_history); their duplicate elimination
        # must keep consulting the one cache and history the problem fills, not a frozen copy
        return self

    @property
    def n_unique(self) -> int:
        """Unique designs evaluated in this run (cache hits from before the run included)."""
        return len(self.run_designs)

    @property
    def n_reused(self) -> int:
        """Designs of this run whose evaluation was known beforehand (not recomputed)."""
        return sum(1 for k in self.run_designs if k in self._preloaded)

    def decode(self, genome: Genome) -> Decoded:
        """The design key of ``genome`` (memoised)."""
        found = self._decoded.get(genome)
        if found is None:
            design = decode(self.problem.space, genome)
            features = () if design.mesh is None else self._describe(design.mesh)
            found = Decoded(design.key, design.reason, design.n_strips, features)
            self._decoded[genome] = found
        return found

    def identity(self, genome: Genome) -> Identity:
        """What makes two genomes the same design: the design key or, for a genome without a
        design, its reason (invalid genomes of one reason get the same penalty and constraint,
        so to the search they are one non-design: once seen, proposing another is waste)."""
        d = self.decode(genome)
        return d.key if d.key is not None else ("invalid", d.reason)

    def seen(self, identity: Identity) -> bool:
        """Whether this run has already evaluated the design (or invalid reason) of
        ``identity``."""
        if isinstance(identity, bytes):
            return identity in self.run_designs
        return identity[1] in self.run_reasons

    def evaluate(self, genomes: Sequence[Genome], generation: int) -> list[Record | Decoded]:
        """Evaluate genomes; return, per genome, its record or (invalid genome) its decoding.

        Each design not in the cache is evaluated once, on the executor.
        """
        decoded = [self.decode(g) for g in genomes]
        todo: dict[bytes, Genome] = {}
        for genome, d in zip(genomes, decoded, strict=True):
            if d.key is not None and d.key not in self.cache:
                todo.setdefault(d.key, genome)
        self.evaluate_keys(todo.items(), generation)
        for genome, d in zip(genomes, decoded, strict=True):
            self.run_genomes.setdefault(genome, generation)
            if d.key is None:
                self.run_reasons.setdefault(d.reason, generation)
            else:
                self.run_designs.setdefault(d.key, generation)
        return [self.cache[d.key] if d.key is not None else d for d in decoded]

    def evaluate_keys(self, designs: Iterable[tuple[bytes, Genome]], generation: int) -> None:
        """Evaluate the given (key, representative genome) pairs that are not cached yet.

        Raises
        ------
        RuntimeError
            If a worker decodes a genome to another key than the driver (workers running
            another version of the package or of its dependencies).
        """
        todo = [(k, g) for k, g in designs if k not in self.cache]
        indices = [genome_index(g) for _, g in todo]
        for i, record in self.executor.imap(self.task, indices):
            if record.key != todo[i][0]:
                raise RuntimeError(
                    f"a worker decoded genome {indices[i]} to another design key than this "
                    "process: do the workers run the same grammar_evo and igraph versions?"
                )
            self.cache[record.key] = record
            self.n_calls += 1
            if self.on_record is not None:
                self.on_record(record, generation)
