"""The designs of a stored run, rebuilt for pictures: the store keeps each design's genome and
the problem's name and parameters, not its dense geometry, so a report decodes the genome again
and re-runs the problem's evaluator, keeping the final dense mesh it exposes.

Each rebuilt design also carries the strip group (the gene) of each of its strips: the strips
that survive the deletion of the cleared groups are followed through the density reduction
(:func:`strip_genes`), so that the pictures can colour a strip by the gene that keeps it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace, decode, parse_genome
from grammar_evo.grammar.deletion import delete_strips, surviving_strips
from grammar_evo.grammar.density import density_strips
from grammar_evo.mesh.isomorphism import isomorphisms
from grammar_evo.mesh.quadmesh import QuadMesh

# attribute names under which evaluations expose a dense mesh (a mapping: its last value), as
# search.records looks for them
DENSE_ATTRIBUTES = ("dense", "dense_mesh", "geometry", "mesh")
# automorphisms tried when matching a tracked mesh to the decoded one (symmetric designs have
# several; the closest in position is kept)
_MAX_MATCHES = 200


@dataclass(frozen=True)
class RebuiltDesign:
    """One design decoded and evaluated again.

    Attributes
    ----------
    design : str
        The design id (as in the tables).
    genome : str
    mesh : QuadMesh
        The decoded (density-reduced) coarse mesh.
    dense : object or None
        The final dense mesh of the evaluation (a :class:`~grammar_evo.geometry.DenseMesh`),
        None when the evaluator exposes none.
    strip_genes : tuple or None
        For each strip of ``mesh``, the genes (strip groups of the design space) of the
        supermesh strips it comes from; None when the strips could not be followed.
    note : str
        What could not be rebuilt, or "".
    """

    design: str
    genome: str
    mesh: QuadMesh
    dense: Any
    strip_genes: tuple[tuple[int, ...], ...] | None
    note: str = ""


def dense_of(evaluation: Any) -> Any:
    """Return the final dense mesh an evaluation exposes (any object with ``vertices`` and
    ``faces`` under one of :data:`DENSE_ATTRIBUTES`; of a mapping, its last value), or None."""
    for name in DENSE_ATTRIBUTES:
        value = getattr(evaluation, name, None)
        if isinstance(value, Mapping):
            value = next(reversed(list(value.values())), None)
        if value is not None and hasattr(value, "vertices") and hasattr(value, "faces"):
            return value
    return None


def _compose(first: dict[int, int], then: dict[int, int]) -> dict[int, int]:
    return {s: then[t] for s, t in first.items() if t in then}


def _tracked_reduction(
    space: DesignSpace, genome: tuple[bool, ...]
) -> tuple[QuadMesh, dict[int, int]] | None:
    """The decoded mesh rebuilt one deletion at a time, and supermesh strip → its strip;
    None if a step is not valid (then the decoding differs from this one)."""
    mesh = space.supermesh
    strips = {s: s for s in range(mesh.n_strips)}
    cleared = space.cleared_strips(genome)
    steps = [cleared] if cleared else []
    while True:
        for chosen in steps:
            deletion = delete_strips(mesh, chosen)
            if not deletion.valid or deletion.mesh is None:
                return None
            strips = _compose(strips, surviving_strips(mesh, deletion))
            mesh = deletion.mesh
        density = density_strips(mesh)
        if not density:
            return mesh, strips
        steps = [(density[0],)]


def _closest_match(tracked: QuadMesh, target: QuadMesh) -> dict[int, int] | None:
    """The vertex isomorphism tracked → target that moves vertices least, or None."""
    best, best_cost = None, np.inf
    for k, phi in enumerate(isomorphisms(tracked, target)):
        if k == _MAX_MATCHES:
            break
        order = np.array(sorted(phi))
        cost = float(
            np.sum((tracked.vertices[order] - target.vertices[[phi[v] for v in order]]) ** 2)
        )
        if cost < best_cost:
            best, best_cost = phi, cost
    return best


def strip_genes(
    space: DesignSpace, genome: tuple[bool, ...], mesh: QuadMesh
) -> tuple[tuple[int, ...], ...] | None:
    """Return, for each strip of the decoded mesh ``mesh`` of ``genome``, the genes of the
    supermesh strips it comes from (sorted; empty for none), or None when they cannot be
    followed (the reduction rebuilt here does not end in a mesh isomorphic to ``mesh``).

    The cleared groups are deleted, then the density-only strips one at a time, following
    each surviving strip (:func:`~grammar_evo.grammar.deletion.surviving_strips`); the mesh
    reached is matched to ``mesh`` by the isomorphism closest in vertex positions.
    """
    rebuilt = _tracked_reduction(space, genome)
    if rebuilt is None:
        return None
    tracked, strips = rebuilt
    phi = _closest_match(tracked, mesh)
    if phi is None:
        return None
    gene_of = {s: g for g, group in enumerate(space.groups) for s in group}
    genes: list[set[int]] = [set() for _ in range(mesh.n_strips)]
    own = tracked.strips.edge_strip
    target = mesh.strips.edge_strip
    # a tracked strip's rungs map onto one strip of mesh
    to_target = {}
    for (u, v), s in own.items():
        a, b = phi[u], phi[v]
        to_target.setdefault(s, target[(a, b) if a < b else (b, a)])
    for supermesh_strip, s in strips.items():
        if s in to_target:
            genes[to_target[s]].add(gene_of[supermesh_strip])
    return tuple(tuple(sorted(g)) for g in genes)


def rebuild_design(problem: DesignProblem, design: str, genome: str) -> RebuiltDesign:
    """Decode ``genome`` in the problem's design space, evaluate it again and return its
    pictures' material.

    Raises
    ------
    ValueError
        If the genome does not fit the design space or decodes to an invalid design (the
        store's problem differs from ``problem``).
    """
    if len(genome) != problem.space.n_genes or set(genome) - {"0", "1"}:
        raise ValueError(
            f"design {design}: genome {genome!r} is not a string of "
            f"{problem.space.n_genes} 0/1 genes of problem {problem.name!r}"
        )
    bits = parse_genome(genome)
    decoded = decode(problem.space, bits)
    if decoded.mesh is None:
        raise ValueError(
            f"design {design}: genome {genome} decodes to no design "
            f"({decoded.reason}): is the store's problem {problem.name!r}?"
        )
    notes = []
    try:
        evaluation = problem.evaluator.evaluate(decoded.mesh)
        dense = dense_of(evaluation)
        if dense is None:
            notes.append("the evaluator keeps no dense geometry: the coarse mesh is drawn")
    except Exception as err:  # noqa: BLE001 - a picture is missing, the report goes on
        dense = None
        notes.append(f"evaluating it again failed ({type(err).__name__}: {err})")
    genes = strip_genes(problem.space, bits, decoded.mesh)
    if genes is None:
        notes.append(
            "its strips could not be followed to the strip groups: coloured by its own strips"
        )
    return RebuiltDesign(design, genome, decoded.mesh, dense, genes, "; ".join(notes))


def rebuild_designs(
    problem: DesignProblem, designs: Sequence[str], genomes: Sequence[str]
) -> list[RebuiltDesign]:
    """:func:`rebuild_design` of each design id and genome, in order.

    Raises
    ------
    ValueError
        As :func:`rebuild_design`, or if the two sequences differ in length.
    """
    if len(designs) != len(genomes):
        raise ValueError(f"{len(designs)} design ids for {len(genomes)} genomes")
    return [rebuild_design(problem, d, g) for d, g in zip(designs, genomes, strict=True)]
