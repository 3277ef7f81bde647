"""The strip deletion rule: collapse strips, merging the two ends of each of their rungs."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from grammar_evo.errors import MeshError
from grammar_evo.mesh import QuadMesh


@dataclass(frozen=True)
class Deletion:
    """The result of :func:`delete_strips`.

    Attributes
    ----------
    mesh : QuadMesh or None
        The new mesh; None when the result is not a valid mesh (see ``reason``).
    strips : frozenset of int
        The strips asked for.
    collateral : frozenset of int
        Other strips of the input that no longer exist: all their faces were deleted or
        degenerated.
    vertex_map : dict
        Old vertex → new vertex, for the old vertices that remain in the result.
    face_map : tuple of int
        New face → the old face it comes from.
    polyedges : dict
        Deleted strip (asked for or collateral) → the polyedge it collapsed into, as new
        vertices (a closed polyedge does not repeat its start; a single vertex is possible).
    boundaries_changed, euler_changed : bool
        Whether the number of boundaries or the Euler characteristic differs from the input's.
    reason : str or None
        Why the result is invalid; None when it is a valid mesh.
    """

    mesh: QuadMesh | None
    strips: frozenset[int]
    collateral: frozenset[int]
    vertex_map: dict[int, int]
    face_map: tuple[int, ...]
    polyedges: dict[int, tuple[int, ...]] = field(repr=False)
    boundaries_changed: bool
    euler_changed: bool
    reason: str | None

    @property
    def valid(self) -> bool:
        """True when the result is a valid mesh."""
        return self.reason is None

    @property
    def keeps_topology(self) -> bool:
        """True when the result is valid with the same boundaries and Euler characteristic."""
        return self.reason is None and not self.boundaries_changed and not self.euler_changed

    @property
    def n_deleted(self) -> int:
        """Number of strips gone: asked for plus collateral."""
        return len(self.strips) + len(self.collateral)


def _merge_classes(n: int, rungs: Iterable[tuple[int, int]]) -> list[int]:
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in rungs:
        ra, rb = find(a), find(b)
        if ra != rb:
            if ra < rb:
                parent[rb] = ra
            else:
                parent[ra] = rb
    return [find(x) for x in range(n)]


def _collapse_face(f: tuple[int, ...]) -> tuple[int, int, int, int] | None:
    """The merged face as a quad, a pseudo-quad ``(a, b, p, p)``, or None if more degenerate."""
    a, b, c, d = f
    distinct = len({a, b, c, d})
    if distinct == 4:
        return (a, b, c, d)
    if distinct == 3:
        for i in range(4):
            if f[i] == f[(i + 1) % 4]:
                r = (i + 2) % 4
                return (f[r], f[(r + 1) % 4], f[(r + 2) % 4], f[(r + 3) % 4])
    return None


def _vertex_priority(mesh: QuadMesh) -> np.ndarray:
    """Rank deciding where a merged vertex goes: boundary corners, then boundary vertices,
    then interior singularities, then regular vertices."""
    prio = np.zeros(mesh.n_vertices, dtype=int)
    val = mesh.valences
    for v in mesh.singularities:
        prio[v] = 1
    for v in mesh.boundary_vertices:
        prio[v] = 3 if val[v] != 3 else 2
    return prio


def delete_strips(mesh: QuadMesh, strips: Iterable[int]) -> Deletion:
    """Delete strips from a mesh.

    The faces of the strips go and the two ends of each of their rungs merge. A quad that
    degenerates into ``(a, b, c, c)`` becomes a pseudo-quad; anything more degenerate is
    removed. The input is not modified.

    Returns
    -------
    Deletion
        The new mesh (or the reason it is not a valid mesh), the vertex map, the collateral
        deletions and whether boundaries or Euler characteristic changed.

    Raises
    ------
    IndexError
        If a strip index is not a strip of ``mesh``.
    """
    structure = mesh.strips
    deleted = frozenset(int(s) for s in strips)
    for s in deleted:
        if not 0 <= s < len(structure.strips):
            raise IndexError(f"strip {s} is not a strip of the mesh ({len(structure)} strips)")
    gone_faces = set()
    rungs = []
    for s in deleted:
        strip = structure.strips[s]
        gone_faces.update(strip.faces)
        rungs.extend(strip.rungs)
    root = _merge_classes(mesh.n_vertices, rungs)

    new_faces = []
    face_map = []
    for fi, f in enumerate(mesh.faces):
        if fi in gone_faces:
            continue
        merged = _collapse_face(tuple(root[v] for v in f))
        if merged is not None:
            new_faces.append(merged)
            face_map.append(fi)
    surviving = set(face_map)
    collateral = frozenset(
        s
        for s, strip in enumerate(structure.strips)
        if s not in deleted and not surviving.intersection(strip.faces)
    )

    used = sorted({v for f in new_faces for v in f})
    index = {r: i for i, r in enumerate(used)}
    vertex_map = {v: index[root[v]] for v in range(mesh.n_vertices) if root[v] in index}
    faces = [tuple(index[v] for v in f) for f in new_faces]
    xyz = _merged_positions(mesh, root, used)

    polyedges = {}
    for s in deleted | collateral:
        path = [vertex_map.get(a, -1) for (a, _b) in structure.strips[s].rungs]
        collapsed = [v for i, v in enumerate(path) if i == 0 or v != path[i - 1]]
        if structure.strips[s].closed and len(collapsed) > 1 and collapsed[0] == collapsed[-1]:
            collapsed.pop()
        polyedges[s] = tuple(collapsed)

    reason = None
    result = None
    if not faces:
        reason = "empty mesh: every face was deleted"
    else:
        try:
            result = QuadMesh(xyz, faces)
        except MeshError as err:
            reason = str(err)
    return Deletion(
        mesh=result,
        strips=deleted,
        collateral=collateral,
        vertex_map=vertex_map,
        face_map=tuple(face_map),
        polyedges=polyedges,
        boundaries_changed=result is not None and result.n_boundaries != mesh.n_boundaries,
        euler_changed=result is not None
        and result.euler_characteristic != mesh.euler_characteristic,
        reason=reason,
    )


def _merged_positions(mesh: QuadMesh, root: list[int], used: list[int]) -> np.ndarray:
    """Place each merged vertex at the mean of its members of highest priority, so that
    boundary corners and the boundary keep their shape."""
    xyz = mesh.vertices
    prio = _vertex_priority(mesh)
    members: dict[int, list[int]] = {}
    rank: dict[int, int] = {}
    for v in range(mesh.n_vertices):
        r, p = root[v], prio[v]
        best = rank.get(r, -1)
        if p > best:
            rank[r] = p
            members[r] = [v]
        elif p == best:
            members[r].append(v)
    out = np.empty((len(used), 3))
    for i, r in enumerate(used):
        group = members[r]
        out[i] = xyz[group[0]] if len(group) == 1 else xyz[group].mean(axis=0)
    return out


def surviving_strips(mesh: QuadMesh, deletion: Deletion) -> dict[int, int]:
    """Return old strip → new strip for the strips of ``mesh`` that survive ``deletion``.

    Raises
    ------
    ValueError
        If the deletion has no valid result mesh.
    """
    if deletion.mesh is None:
        raise ValueError(f"the deletion has no result mesh: {deletion.reason}")
    new = deletion.mesh
    vmap = deletion.vertex_map
    new_edge_strip = new.strips.edge_strip
    old = mesh.strips
    out: dict[int, int] = {}
    for of in deletion.face_map:
        face = mesh.faces[of]
        for direction, s in enumerate(old.face_strips[of]):
            if s in out:
                continue
            # one of the two rungs of the strip in this face survives as an edge
            for pos in (direction, direction + 2):
                a, b = vmap[face[pos]], vmap[face[(pos + 1) % 4]]
                if a != b:
                    out[s] = new_edge_strip[(a, b) if a < b else (b, a)]
                    break
    return out
