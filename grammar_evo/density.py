"""Density reduction: drop strips that only add density, as the paper's 2×2 versus 1×1 grid.

A strip is *density only* when deleting it alone keeps a valid mesh with the same boundaries
and Euler characteristic, deletes no other strip, and changes no singular vertex: every singular
vertex maps to a distinct vertex with the same (valence, on boundary, is pole), and the result
has no other singular vertex.

:func:`reduce_density` deletes such strips one at a time until none is left. At each step the
strip deleted is the first density-only one in an order given by a canonical labelling of the
mesh's vertices: isomorphic inputs are the same labelled graph under their canonical labels, so
they delete corresponding strips and the result depends on the isomorphism class of the input
alone. Tests also check that other orders of removal reach isomorphic results.
"""

from __future__ import annotations

from grammar_evo.deletion import Deletion, delete_strips
from grammar_evo.isomorphism import canonical_labels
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


def _may_be_density(mesh: QuadMesh, s: int) -> bool:
    """A necessary condition for strip ``s`` to be density only, read off the mesh without
    deleting anything: no collateral strip, no neighbour losing an edge, and each merged
    vertex with the signature of its one singular member (or regular without one).

    Degenerate cases it cannot judge locally (a kept face with two merged corners) answer True,
    leaving the decision to the full deletion.
    """
    structure = mesh.strips
    strip = structure.strips[s]
    faces = set(strip.faces)
    for f in strip.faces:
        for other in structure.face_strips[f]:
            if other != s and faces.issuperset(structure.strips[other].faces):
                return False
    root: dict[int, int] = {}

    def find(x: int) -> int:
        while root.get(x, x) != x:
            x = root[x]
        return x

    for a, b in strip.rungs:
        ra, rb = find(a), find(b)
        if ra != rb:
            root[max(ra, rb)] = min(ra, rb)
    on_rungs = {v for r in strip.rungs for v in r}
    members: dict[int, list[int]] = {}
    for v in on_rungs:
        members.setdefault(find(v), []).append(v)
    nbrs = mesh.vertex_neighbours
    touched = set()
    for group in members.values():
        for v in group:
            for f in mesh.vertex_faces(v):
                if f not in faces:
                    touched.add(f)
    for f in touched:
        corners = [find(v) for v in mesh.cycles[f]]
        if len(set(corners)) < len(corners):
            return True
    singular = set(mesh.singularities)
    bnd = mesh.boundary_vertices
    poles = mesh.poles
    for r, group in members.items():
        merged = {find(x) for v in group for x in nbrs(v)} - {r}
        on_boundary = any(v in bnd for v in group)
        pole = any(v in poles for v in group)
        signature = (len(merged), on_boundary, pole)
        special = [v for v in group if v in singular]
        if len(special) > 1:
            return False
        if special:
            if signature != mesh.singularity_signature(special[0]):
                return False
        elif pole or signature[0] != (3 if on_boundary else 4):
            return False
        for v in group:
            for x in nbrs(v):
                if x not in on_rungs and len({find(y) for y in nbrs(x)}) != len(nbrs(x)):
                    return False
    return True


def density_strips(mesh: QuadMesh) -> tuple[int, ...]:
    """Return the strips of ``mesh`` that are density only."""
    return tuple(
        s for s in range(mesh.n_strips)
        if _may_be_density(mesh, s) and is_density_deletion(mesh, delete_strips(mesh, [s]))
    )


def _canonical_strip_order(mesh: QuadMesh) -> list[int]:
    """Strips ordered by their least rung under the canonical vertex labels."""
    labels = canonical_labels(mesh)

    def name(s: int) -> tuple[int, int]:
        pairs = [(labels[a], labels[b]) for a, b in mesh.strips[s].rungs if a != b]
        return min((min(p), max(p)) for p in pairs)

    return sorted(range(mesh.n_strips), key=name)


def reduce_density(mesh: QuadMesh) -> QuadMesh:
    """Return ``mesh`` with density-only strips deleted until none is left.

    Each step deletes the first density-only strip in canonical order (by canonical vertex
    labels), so isomorphic inputs make corresponding choices and reach isomorphic results.
    """
    while True:
        for s in _canonical_strip_order(mesh):
            if not _may_be_density(mesh, s):
                continue
            deletion = delete_strips(mesh, [s])
            if is_density_deletion(mesh, deletion):
                mesh = deletion.mesh
                break
        else:
            return mesh
