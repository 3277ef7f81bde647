"""Density reduction: drop strips that only add density, as the paper's 2×2 versus 1×1 grid.

A strip is *density only* when deleting it alone keeps a valid mesh with the same boundaries
and Euler characteristic, deletes no other strip, and changes no singular vertex: every singular
vertex maps to a distinct vertex with the same (valence, on boundary, is pole), and the result
has no other singular vertex.

:func:`reduce_density` deletes such strips one at a time until none is left. At each step the
candidate deleted is the one whose result has the least canonical key, which makes the result a
function of the isomorphism class of the input alone (isomorphic inputs have isomorphic
candidate sets, so they make the same choices); tests also check that other orders of removal
reach isomorphic results.
"""

from __future__ import annotations

from grammar_evo.deletion import Deletion, delete_strips
from grammar_evo.isomorphism import canonical_key
from grammar_evo.mesh import QuadMesh


def is_density_deletion(mesh: QuadMesh, deletion: Deletion) -> bool:
    """Return True when ``deletion`` (of one strip of ``mesh``) changes no singular vertex."""
    if not deletion.keeps_topology or deletion.collateral or len(deletion.strips) != 1:
        return False
    new = deletion.mesh
    vmap = deletion.vertex_map
    images = set()
    for v in mesh.singularities:
        w = vmap.get(v)
        if w is None or w in images:
            return False
        if new.singularity_signature(w) != mesh.singularity_signature(v):
            return False
        images.add(w)
    return images == set(new.singularities)


def density_strips(mesh: QuadMesh) -> tuple[int, ...]:
    """Return the strips of ``mesh`` that are density only."""
    return tuple(
        s for s in range(mesh.n_strips) if is_density_deletion(mesh, delete_strips(mesh, [s]))
    )


def reduce_density(mesh: QuadMesh) -> QuadMesh:
    """Return ``mesh`` with density-only strips deleted until none is left.

    Each step deletes the density-only strip whose result has the least canonical key.
    """
    while True:
        best = None
        for s in range(mesh.n_strips):
            deletion = delete_strips(mesh, [s])
            if is_density_deletion(mesh, deletion):
                key = canonical_key(deletion.mesh)
                if best is None or key < best[0]:
                    best = (key, deletion.mesh)
        if best is None:
            return mesh
        mesh = best[1]
