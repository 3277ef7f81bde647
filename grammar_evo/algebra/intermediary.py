"""Intermediary meshes: deleting combinations of the dissimilar strips of a supermesh
(Oval et al., section 2.3.2, eq. 14).

For ``Δn`` dissimilar strips there are ``2^Δn`` combinations of deletions: none gives the
supermesh, all of them a submesh, and the ``2^Δn - 2`` others the intermediary meshes, with
strictly between ``n0`` and ``n0 + Δn`` strips. Only clean deletions are kept (as in the
distance: no collateral deletion, same boundaries, exactly ``|S|`` strips fewer), and results
are deduplicated by canonical key.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from itertools import combinations

from grammar_evo.algebra._search import is_clean
from grammar_evo.algebra.union import COMMON, Supermesh
from grammar_evo.grammar.deletion import Deletion, delete_strips
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh


@dataclass(frozen=True)
class Intermediary:
    """An intermediary mesh.

    Attributes
    ----------
    mesh : QuadMesh
    deletions : tuple of Deletion
        Every combination of the given strips (of the supermesh) whose clean deletion gives a
        mesh isomorphic to ``mesh``, sorted by deleted strips; ``mesh`` is the first one's.
    provenance : tuple of (int or None) or None
        For each strip of ``mesh``: the input it comes from, None for a common strip (as in
        :class:`~grammar_evo.algebra.union.Supermesh`); None when built from a bare mesh or
        when the strips could not be traced one to one through the deletion.
    """

    mesh: QuadMesh
    deletions: tuple[Deletion, ...]
    provenance: tuple[int | None, ...] | None


def strip_map(mesh: QuadMesh, deletion: Deletion) -> dict[int, int]:
    """Return old strip → new strip for the strips of ``mesh`` that survive ``deletion``.

    A surviving strip is found again through one of its rungs whose two ends stay distinct.
    """
    vmap = deletion.vertex_map
    new_edges = deletion.mesh.strips.edge_strip
    out = {}
    gone = deletion.strips | deletion.collateral
    for s, strip in enumerate(mesh.strips):
        if s in gone:
            continue
        for a, b in strip.rungs:
            u, v = vmap.get(a), vmap.get(b)
            if u is not None and v is not None and u != v:
                t = new_edges.get((u, v) if u < v else (v, u))
                if t is not None:
                    out[s] = t
                    break
    return out


def intermediary(
    supermesh: Supermesh | QuadMesh, strips: Iterable[int] | None = None
) -> tuple[Intermediary, ...]:
    """Return the non-isomorphic meshes obtained by deleting, cleanly, a proper non-empty
    subset of ``strips`` from ``supermesh``.

    Parameters
    ----------
    supermesh : Supermesh or QuadMesh
    strips : iterable of int, optional
        Strips of the mesh that may be deleted; by default the dissimilar strips of a
        :class:`~grammar_evo.algebra.union.Supermesh` (required for a bare mesh).

    Returns
    -------
    tuple of Intermediary
        In order of first appearance (fewest deletions first, then lexicographic).

    Raises
    ------
    ValueError
        If ``strips`` is missing for a bare mesh, or names a strip not in the mesh.

    Examples
    --------
    >>> supermesh = ge.union([ge.grid(3, 1), ge.grid(2, 2)]).supermeshes[0]  # a 3 x 2 grid
    >>> sorted(it.mesh.n_faces for it in ge.intermediary(supermesh))  # the inputs, 3 x 1 and 2 x 2
    [3, 4]
    """
    if isinstance(supermesh, Supermesh):
        mesh, provenance = supermesh.mesh, supermesh.provenance
        chosen = supermesh.dissimilar if strips is None else tuple(strips)
    else:
        if strips is None:
            raise ValueError("the strips to delete are required for a bare QuadMesh")
        mesh, provenance, chosen = supermesh, None, tuple(strips)
    chosen = tuple(sorted(set(int(s) for s in chosen)))
    for s in chosen:
        if not 0 <= s < mesh.n_strips:
            raise ValueError(f"strip {s} is not a strip of the mesh ({mesh.n_strips} strips)")
    found: dict[bytes, list[Deletion]] = {}
    for size in range(1, len(chosen)):
        for subset in combinations(chosen, size):
            d = delete_strips(mesh, subset)
            if is_clean(mesh, d):
                found.setdefault(canonical_key(d.mesh), []).append(d)
    out = []
    for deletions in found.values():
        first = deletions[0]
        prov = None
        mapping = strip_map(mesh, first)
        if provenance is not None and sorted(mapping.values()) == list(range(first.mesh.n_strips)):
            new_prov: list = [COMMON] * first.mesh.n_strips
            for old, new in mapping.items():
                new_prov[new] = provenance[old]
            prov = tuple(new_prov)
        out.append(Intermediary(first.mesh, tuple(deletions), prov))
    return tuple(out)
