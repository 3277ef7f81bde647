"""Designs and genomes: a genome is a bitmask over the strip groups of a union supermesh.

Bit i = 1 keeps group i. Decoding deletes the strips of the cleared groups from the supermesh
and reduces the density of the result. Two keys describe the reduced mesh:

* its *topology* key, the canonical key of its isomorphism class (the paper's mesh equality:
  isomorphic designs and redundant denser versions are one);
* its *design* key, what a search deduplicates and caches by: the topology key refined by the
  space's ``anchors`` (the evaluator's, see :meth:`grammar_evo.evaluators.Evaluator.anchors`),
  vertex labels tying the mesh to the problem's features (the coarse vertices put on the
  supports), least over the problem's symmetries. Two genomes share a design key exactly when
  the evaluator analyses the same structure; without anchors it is the topology key.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from grammar_evo.design.groups import StripGroups
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.isomorphism import design_keys
from grammar_evo.mesh.quadmesh import QuadMesh

Genome = tuple[bool, ...]
Anchors = Callable[[QuadMesh], Any]
"""Vertex labellings of a design mesh, one row per symmetry of the problem (or None)."""


@dataclass(frozen=True)
class DesignSpace:
    """A supermesh and its strip groups: the genes of the search.

    Raises
    ------
    ConfigError
        If the groups do not partition the supermesh's strips.

    Examples
    --------
    >>> space = ge.DesignSpace(ge.grid(3, 2), ((0, 1, 2), (3, 4)))
    >>> space.n_genes, space.cleared_strips((True, False))
    (2, (3, 4))
    """

    supermesh: QuadMesh
    groups: StripGroups
    anchors: Anchors | None = field(default=None, compare=False)
    """Labels the design key adds to the topology (see the module); None: topology only."""
    reduce: Callable[[QuadMesh], QuadMesh] | None = field(default=None, compare=False)
    """The density rule: a decoded mesh to its design mesh; None: :func:`reduce_density` (see
    :mod:`grammar_evo.design.density_options` for the narrower rule)."""

    def __post_init__(self) -> None:
        flat = sorted(s for g in self.groups for s in g)
        if flat != list(range(self.supermesh.n_strips)):
            raise ConfigError(
                f"strip groups must partition the {self.supermesh.n_strips} strips of the "
                f"supermesh, got {[list(g) for g in self.groups]}"
            )

    @property
    def n_genes(self) -> int:
        return len(self.groups)

    def cleared_strips(self, genome: Genome) -> tuple[int, ...]:
        """The supermesh strips deleted by ``genome`` (those of its cleared groups)."""
        return tuple(
            sorted(s for bit, g in zip(genome, self.groups, strict=True) if not bit for s in g)
        )


@dataclass(frozen=True)
class Design:
    """A decoded genome.

    Attributes
    ----------
    genome : tuple of bool
    mesh : QuadMesh or None
        The density-reduced design mesh; None when invalid.
    key : bytes or None
        Design key of ``mesh``: its canonical key with the space's anchors (the topology key
        when the space has none).
    reason : str or None
        Why the design is invalid (None when valid).
    n_strips : int
        Strips of the decoded mesh before density reduction (0 when invalid).
    topology : bytes or None
        Canonical key of ``mesh`` alone (the paper's isomorphism class).
    """

    genome: Genome
    mesh: QuadMesh | None
    key: bytes | None
    reason: str | None
    n_strips: int = 0
    topology: bytes | None = None

    @property
    def valid(self) -> bool:
        return self.reason is None


def as_genome(bits: Sequence[int | bool] | int, n_genes: int) -> Genome:
    """Return ``bits`` as a genome of ``n_genes`` booleans; an int is read bit i = gene i.

    Raises
    ------
    ValueError
        If the length is wrong or the int does not fit.
    """
    if isinstance(bits, int):
        if not 0 <= bits < 2**n_genes:
            raise ValueError(f"genome integer {bits} does not fit {n_genes} genes")
        return tuple(bool(bits >> i & 1) for i in range(n_genes))
    genome = tuple(bool(b) for b in bits)
    if len(genome) != n_genes:
        raise ValueError(f"genome has {len(genome)} genes, the design space {n_genes}")
    return genome


def genome_index(genome: Genome) -> int:
    """Return the integer of a genome (bit i = gene i)."""
    return sum(1 << i for i, bit in enumerate(genome) if bit)


def decode(space: DesignSpace, genome: Genome) -> Design:
    """Decode a genome into a design; an invalid design carries its reason, never raises.

    Examples
    --------
    >>> space = ge.DesignSpace(ge.grid(3, 2), ((0,), (1,), (2,), (3,), (4,)))
    >>> design = ge.decode(space, (True, False, True, True, True))
    >>> design.valid, design.key == ge.canonical_key(ge.grid(1, 1))  # density reduced
    (True, True)
    >>> ge.decode(space, (False,) * 5).reason
    'invalid mesh: empty mesh: every face was deleted'
    """
    genome = as_genome(genome, space.n_genes)
    mesh, reason = delete_cleared(space, genome)
    if mesh is None:
        return Design(genome, None, None, reason)
    reduced = (space.reduce or reduce_density)(mesh)
    topology, key = _keys(space, reduced)
    return Design(genome, reduced, key, None, mesh.n_strips, topology)


def design_key(space: DesignSpace, mesh: QuadMesh) -> bytes:
    """Return the design key ``space`` gives the mesh ``mesh`` (density reduced first, as
    decoding does): how a mesh made elsewhere, an input design say, is found among the
    space's designs.

    Examples
    --------
    >>> space = ge.DesignSpace(ge.grid(3, 2), ((0,), (1,), (2,), (3,), (4,)))
    >>> design_key(space, ge.grid(2, 2)) == ge.decode(space, (True,) * 5).key
    True
    """
    reduced = (space.reduce or reduce_density)(mesh)
    return _keys(space, reduced)[1]


def _keys(space: DesignSpace, reduced: QuadMesh) -> tuple[bytes, bytes]:
    # the topology key, and it refined by the anchors where the space has them
    return design_keys(reduced, None if space.anchors is None else space.anchors(reduced))


def delete_cleared(space: DesignSpace, genome: Genome) -> tuple[QuadMesh | None, str | None]:
    """Return the supermesh without the strips of the genome's cleared groups, before any
    density reduction, and None; or None and the reason the result is no design (an invalid
    mesh, or one with other boundaries or another Euler characteristic than the supermesh)."""
    cleared = space.cleared_strips(as_genome(genome, space.n_genes))
    if not cleared:
        return space.supermesh, None
    deletion = delete_strips(space.supermesh, cleared)
    if not deletion.valid:
        return None, f"invalid mesh: {deletion.reason}"
    if deletion.boundaries_changed:
        return None, "the number of boundaries changes"
    if deletion.euler_changed:
        return None, "the Euler characteristic changes"
    return deletion.mesh, None


def with_anchors(space: DesignSpace, evaluator) -> DesignSpace:
    """Return ``space`` with the anchors of ``evaluator`` (its ``anchors`` method, if any),
    unless it already has its own."""
    own = getattr(evaluator, "anchors", None)
    if space.anchors is not None or own is None:
        return space
    return replace(space, anchors=own)


def genome_string(genome: Genome) -> str:
    """A genome as stored: a string of 0/1, gene 0 first."""
    return "".join("1" if b else "0" for b in genome)


def parse_genome(text: str) -> Genome:
    """The inverse of :func:`genome_string`."""
    return tuple(c == "1" for c in text)
