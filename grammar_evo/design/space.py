"""Designs and genomes: a genome is a bitmask over the strip groups of a union supermesh.

Bit i = 1 keeps group i. Decoding deletes the strips of the cleared groups from the supermesh
and reduces the density of the result; a design's key is the canonical key of that reduced
mesh, so isomorphic designs and redundant denser versions are one design.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from grammar_evo.design.groups import StripGroups
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh

Genome = tuple[bool, ...]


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
        return tuple(sorted(s for bit, g in zip(genome, self.groups, strict=True) if not bit
                            for s in g))


@dataclass(frozen=True)
class Design:
    """A decoded genome.

    Attributes
    ----------
    genome : tuple of bool
    mesh : QuadMesh or None
        The density-reduced design mesh; None when invalid.
    key : bytes or None
        Canonical key of ``mesh``.
    reason : str or None
        Why the design is invalid (None when valid).
    n_strips : int
        Strips of the decoded mesh before density reduction (0 when invalid).
    """

    genome: Genome
    mesh: QuadMesh | None
    key: bytes | None
    reason: str | None
    n_strips: int = 0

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
    cleared = space.cleared_strips(genome)
    mesh = space.supermesh
    if cleared:
        deletion = delete_strips(mesh, cleared)
        if not deletion.valid:
            return Design(genome, None, None, f"invalid mesh: {deletion.reason}")
        if deletion.boundaries_changed:
            return Design(genome, None, None, "the number of boundaries changes")
        if deletion.euler_changed:
            return Design(genome, None, None, "the Euler characteristic changes")
        mesh = deletion.mesh
    reduced = reduce_density(mesh)
    return Design(genome, reduced, canonical_key(reduced), None, mesh.n_strips)


def genome_string(genome: Genome) -> str:
    """A genome as stored: a string of 0/1, gene 0 first."""
    return "".join("1" if b else "0" for b in genome)


def parse_genome(text: str) -> Genome:
    """The inverse of :func:`genome_string`."""
    return tuple(c == "1" for c in text)
