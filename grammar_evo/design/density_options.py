"""Two density rules for the designs of a space, offered as an option (``density``).

``"full"`` (what :func:`grammar_evo.design.space.decode` does by default): every decoded mesh is
reduced with :func:`grammar_evo.grammar.density.reduce_density`, and two genomes are one design
when their reduced meshes are equal, whether or not the reduced mesh is itself the decoding of
some genome.

``"enumerated"`` (narrower): a decoded mesh is merged only with a coarser mesh that another
genome of the same space decodes to, and that it reaches by deleting density-only strips
(:func:`grammar_evo.grammar.density.density_strips`) one after another, in any order. The 2 × 2
grid then merges with the 1 × 1 grid when both are decoded, but a denser mesh whose coarser
version no genome gives stays a design of its own. Classes are closed under this relation
(union–find), and the design a class stands for is its member with the fewest strips.

The narrower rule is a property of the whole enumeration, so :func:`with_density` decodes every
genome once (without reduction) and gives the space a lookup from each decoded mesh to its
class's design mesh; meant for spaces small enough to enumerate.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

from grammar_evo.design.space import DesignSpace, Genome, as_genome, delete_cleared, genome_index
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import density_strips
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.unionfind import least_members

DENSITY_RULES = ("full", "enumerated")
ENUMERATED_MAX_GENES = 16
"""The narrower rule decodes all 2^genes genomes when the space is made; above this, refused."""


@dataclass(frozen=True)
class RawDesign:
    """A genome decoded without density reduction: its mesh and canonical key, or the reason
    it is no design (then ``mesh`` and ``key`` are None)."""

    genome: Genome
    mesh: QuadMesh | None
    key: bytes | None
    reason: str | None


def decode_raw(space: DesignSpace, genome: Genome | int) -> RawDesign:
    """Return the genome's decoded mesh before density reduction (the validity checks are
    those of :func:`grammar_evo.design.space.decode`)."""
    genome = as_genome(genome, space.n_genes)
    mesh, reason = delete_cleared(space, genome)
    return RawDesign(genome, mesh, None if mesh is None else canonical_key(mesh), reason)


def density_descendants(mesh: QuadMesh) -> dict[bytes, QuadMesh]:
    """Return every mesh reached from ``mesh`` by deleting density-only strips one at a time,
    in any order (``mesh`` itself excluded), by canonical key."""
    seen: dict[bytes, QuadMesh] = {}
    stack = [mesh]
    while stack:
        current = stack.pop()
        for s in density_strips(current):
            child = delete_strips(current, [s]).mesh
            key = canonical_key(child)
            if key not in seen:
                seen[key] = child
                stack.append(child)
    return seen


def merge_into_enumerated(meshes: Mapping[bytes, QuadMesh]) -> dict[bytes, bytes]:
    """Apply the narrower rule to the distinct decoded meshes of an enumeration (by key).

    Returns each key's class representative: the key of the class member with the fewest
    strips (ties broken by key). Two meshes are in one class when one is a density descendant
    (:func:`density_descendants`) of the other, closed transitively.
    """
    keys = sorted(meshes)
    index = {k: i for i, k in enumerate(keys)}
    pairs = [
        (index[k], index[d]) for k in keys for d in density_descendants(meshes[k]) if d in index
    ]
    roots = least_members(len(keys), pairs)
    classes: dict[int, list[bytes]] = {}
    for k in keys:
        classes.setdefault(roots[index[k]], []).append(k)
    out = {}
    for members in classes.values():
        rep = min(members, key=lambda k: (meshes[k].n_strips, k))
        out.update({k: rep for k in members})
    return out


def enumerated_classes(
    raw: Iterable[RawDesign],
) -> tuple[dict[bytes, list[int]], dict[bytes, QuadMesh]]:
    """Return the designs of an enumeration under the narrower rule: representative key →
    genome indices (sorted), and representative key → its (coarsest, unreduced) mesh."""
    valid = [r for r in raw if r.mesh is not None]
    meshes = {r.key: r.mesh for r in valid}
    rep = merge_into_enumerated(meshes)
    genomes: dict[bytes, list[int]] = {}
    for r in valid:
        genomes.setdefault(rep[r.key], []).append(genome_index(r.genome))
    for g in genomes.values():
        g.sort()
    return genomes, {k: meshes[k] for k in genomes}


@dataclass(frozen=True)
class EnumeratedDensity:
    """The narrower rule as a space's ``reduce``: a decoded mesh (by canonical key) to the mesh
    of its class. Raises :class:`ConfigError` for a mesh no genome of the space decodes to."""

    design_of: Mapping[bytes, QuadMesh]

    def __call__(self, mesh: QuadMesh) -> QuadMesh:
        key = canonical_key(mesh)
        if key not in self.design_of:
            raise ConfigError(
                f"density 'enumerated': a mesh of {mesh.n_faces} faces and "
                f"{mesh.n_strips} strips is not the decoding of a genome of the "
                "space it was built for"
            )
        return self.design_of[key]


def with_density(space: DesignSpace, rule: str) -> DesignSpace:
    """Return ``space`` deduplicating its designs by the density rule ``rule``.

    Raises
    ------
    ConfigError
        If ``rule`` is not one of :data:`DENSITY_RULES`, or the narrower rule is asked of a
        space of more than :data:`ENUMERATED_MAX_GENES` genes.
    """
    if rule not in DENSITY_RULES:
        raise ConfigError(f"density must be one of {list(DENSITY_RULES)}, got {rule!r}")
    if rule == "full":
        return replace(space, reduce=None)
    if space.n_genes > ENUMERATED_MAX_GENES:
        raise ConfigError(
            f"density 'enumerated' decodes every genome: {space.n_genes} genes "
            f"exceed {ENUMERATED_MAX_GENES}"
        )
    raws = [decode_raw(space, i) for i in range(2**space.n_genes)]
    valid = {r.key: r.mesh for r in raws if r.mesh is not None}
    rep = merge_into_enumerated(valid)
    return replace(space, reduce=EnumeratedDensity({k: valid[rep[k]] for k in valid}))
