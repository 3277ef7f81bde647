"""Intersection submeshes of N quad meshes (Oval et al., section 2.3.2).

The submeshes of the first two inputs are computed with :func:`distance`; then the submeshes
between each of them and the third input, keeping the non-isomorphic ones with the most
strips; and so on through the inputs. As in the paper this is iterative: a common structure of
all the inputs that is not inside a largest common submesh of the first ones is not searched.

The deletion records of the final submeshes are then collected for every input at once: all
clean deletions of ``n_i - n0`` strips of input i whose result is isomorphic to the submesh.
A composition of clean deletions is a clean deletion (vertex merging is associative and a
strip that would lose all its faces in one go loses them in one of the steps), so every input
has at least one record.
"""

from __future__ import annotations

from collections.abc import Sequence

from grammar_evo.algebra._search import candidates, group_by_key, mesh_signature
from grammar_evo.algebra.distance import (
    Submesh,
    SubmeshDeletion,
    as_record,
    check_same_space,
    distance,
    make_submeshes,
)
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh


def records_for(meshes: Sequence[QuadMesh], sub: QuadMesh) -> list[list[SubmeshDeletion]]:
    """Return, for each mesh, a record of every clean deletion of it whose result is
    isomorphic to ``sub``."""
    key, sig = canonical_key(sub), mesh_signature(sub)
    out = []
    for m in meshes:
        size = m.n_strips - sub.n_strips
        cands = candidates(m, size) if size >= 0 else ()
        groups, _ = group_by_key(m, cands, {sig})
        out.append([as_record(m, c) for c in groups.get(key, [])])
    return out


def intersection(meshes: Sequence[QuadMesh], fast: bool = True) -> tuple[Submesh, ...]:
    """Return the common submeshes of ``meshes``, each with its deletion records per input.

    Parameters
    ----------
    meshes : sequence of QuadMesh
        At least one mesh, all with the same number of boundaries.
    fast : bool
        Passed to :func:`distance`.

    Returns
    -------
    tuple of Submesh
        The non-isomorphic common submeshes with the most strips found by the iterative
        process; empty when two of the inputs (or a submesh and the next input) share no
        submesh. ``records[i]`` lists every way input i reaches the submesh.

    Raises
    ------
    ValueError
        If ``meshes`` is empty or the meshes have different numbers of boundaries.
    TypeError
        If an input is not a QuadMesh.

    Examples
    --------
    >>> subs = ge.intersection([ge.grid(3, 1), ge.grid(2, 2)])
    >>> [ge.is_isomorphic(sub.mesh, ge.grid(2, 1)) for sub in subs]
    [True]
    """
    meshes = list(meshes)
    if not meshes:
        raise ValueError("intersection needs at least one mesh")
    check_same_space(meshes)
    current = [meshes[0]]
    for m in meshes[1:]:
        results = [distance(c, m, fast=fast) for c in current]
        found = [r for r in results if r.submeshes]
        if not found:
            return ()
        n0 = max(r.n0 for r in found)
        reps: dict[bytes, QuadMesh] = {}
        for r in found:
            if r.n0 == n0:
                for s in r.submeshes:
                    reps.setdefault(canonical_key(s.mesh), s.mesh)
        current = list(reps.values())
    return make_submeshes([records_for(meshes, sub) for sub in current])
