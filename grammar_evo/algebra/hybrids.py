"""The family of hybrid meshes of N inputs (Oval et al., section 2.3, Fig. 11).

Submeshes (intersection), supermeshes (union) and intermediary meshes (deletions of
combinations of the dissimilar strips of each supermesh), deduplicated by isomorphism in that
order and without the meshes isomorphic to an input, each with its distance ``d_i`` to every
input, computed by :func:`distance`, and its similarity ``s_i = n_i - d_i`` (eq. 10).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from grammar_evo.algebra.distance import distance
from grammar_evo.algebra.intermediary import intermediary
from grammar_evo.algebra.union import COMMON, UnionResult, union
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh

if TYPE_CHECKING:
    import pandas as pd

KINDS = ("submesh", "supermesh", "intermediary")


@dataclass(frozen=True)
class Hybrids:
    """The result of :func:`hybrids`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per hybrid: ``kind`` (submesh, supermesh, intermediary), ``parent`` (index
        in ``union.supermeshes`` of the supermesh an intermediary or supermesh comes from,
        -1 for a submesh), ``n_strips``, ``n_vertices``, ``n_faces``, ``n_poles``,
        ``n_singularities`` and, for each input i, ``d_i`` and ``s_i``.
    meshes : tuple of QuadMesh
        The mesh of each row.
    provenance : tuple
        For each row, the provenance of its strips (input index, or None for common), or
        None where it could not be traced.
    union : UnionResult
        The union the family was built from (its submeshes and supermeshes).
    """

    table: pd.DataFrame
    meshes: tuple[QuadMesh, ...]
    provenance: tuple[tuple[int | None, ...] | None, ...]
    union: UnionResult


def hybrids(meshes: Sequence[QuadMesh], fast: bool = True, max_orders: int = 24) -> Hybrids:
    """Return the submeshes, supermeshes and intermediary meshes of ``meshes`` with their
    distances and similarities to every input.

    Parameters
    ----------
    meshes : sequence of QuadMesh
        At least one mesh, all with the same number of boundaries.
    fast, max_orders
        Passed to :func:`union` and :func:`distance`.

    Returns
    -------
    Hybrids
        An empty table (with its columns) when the inputs share no submesh.

    Raises
    ------
    ValueError
        If ``meshes`` is empty or the meshes have different numbers of boundaries.
    TypeError
        If an input is not a QuadMesh.

    Examples
    --------
    >>> family = ge.hybrids([ge.grid(3, 1), ge.grid(2, 2)])
    >>> family.table[["kind", "n_strips", "d_0", "d_1"]].values.tolist()
    [['submesh', 3, 1, 1], ['supermesh', 5, 1, 1]]
    """
    meshes = list(meshes)
    u = union(meshes, fast=fast, max_orders=max_orders)
    family: list[tuple[str, int, QuadMesh, tuple | None]] = []
    for sub in u.submeshes:
        family.append(("submesh", -1, sub.mesh, (COMMON,) * sub.mesh.n_strips))
    for p, sm in enumerate(u.supermeshes):
        family.append(("supermesh", p, sm.mesh, sm.provenance))
    for p, sm in enumerate(u.supermeshes):
        family.extend(("intermediary", p, it.mesh, it.provenance) for it in intermediary(sm))
    # the inputs themselves are not hybrids (an intermediary mesh can be one of them)
    seen = {canonical_key(m) for m in meshes}
    rows, kept, provenance = [], [], []
    for kind, parent, mesh, prov in family:
        key = canonical_key(mesh)
        if key in seen:
            continue
        seen.add(key)
        row = dict(
            kind=kind,
            parent=parent,
            n_strips=mesh.n_strips,
            n_vertices=mesh.n_vertices,
            n_faces=mesh.n_faces,
            n_poles=len(mesh.poles),
            n_singularities=len(mesh.singularities),
        )
        for i, m in enumerate(meshes):
            d = distance(mesh, m, fast=fast).distance
            row[f"d_{i}"] = d
            row[f"s_{i}"] = m.n_strips - d
        rows.append(row)
        kept.append(mesh)
        provenance.append(prov)
    columns = [
        "kind",
        "parent",
        "n_strips",
        "n_vertices",
        "n_faces",
        "n_poles",
        "n_singularities",
    ] + [f"{c}_{i}" for i in range(len(meshes)) for c in "ds"]
    import pandas as pd  # on first use: importing the library does not load pandas

    table = pd.DataFrame(rows, columns=columns)
    return Hybrids(table, tuple(kept), tuple(provenance), u)
