"""The strip deletion rule: collapse strips, merging the two ends of each of their rungs."""

from __future__ import annotations

import weakref
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property
from itertools import chain

import numpy as np

from grammar_evo.errors import MeshError, PolyedgeError
from grammar_evo.mesh.polyedges import Polyedge, PolyedgeParts
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.strips import POLE
from grammar_evo.mesh.unionfind import least_members


@dataclass(frozen=True)
class Deletion:
    """The result of :func:`delete_strips`.

    Attributes
    ----------
    mesh : QuadMesh or None
        The new mesh; None when the result is not a valid mesh (see ``reason``).
    source : QuadMesh
        The mesh the strips were deleted from.
    strips : frozenset of int
        The strips asked for.
    collateral : frozenset of int
        Other strips of the input that no longer exist: all their faces were deleted or
        degenerated.
    vertex_map : dict
        Old vertex → new vertex, for the old vertices that remain in the result.
    face_map : tuple of int
        New face → the old face it comes from.
    boundaries_changed, euler_changed : bool
        Whether the number of boundaries or the Euler characteristic differs from the input's.
    reason : str or None
        Why the result is invalid; None when it is a valid mesh.
    rungs, closed, ends : dict
        Deleted strip (asked for or collateral) → its rungs, whether it is closed and its ends,
        as in the input's :class:`~grammar_evo.mesh.strips.Strip`.
    """

    mesh: QuadMesh | None
    source: QuadMesh = field(repr=False, compare=False)
    strips: frozenset[int]
    collateral: frozenset[int]
    vertex_map: dict[int, int]
    face_map: tuple[int, ...]
    boundaries_changed: bool
    euler_changed: bool
    reason: str | None
    rungs: dict[int, tuple[tuple[int, int], ...]] = field(default_factory=dict, repr=False)
    closed: dict[int, bool] = field(default_factory=dict, repr=False)
    ends: dict[int, tuple[str, ...]] = field(default_factory=dict, repr=False)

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

    @cached_property
    def polyedges(self) -> dict[int, Polyedge]:
        """Return, for each deleted strip (asked for or collateral), the polyedge it collapsed
        into, in the vertices of the result and in the convention of
        :mod:`grammar_evo.mesh.polyedges`: a closed strip gives a closed polyedge (its start
        repeated at the end), a pole end of the strip a doubled end, a strip whose rungs all
        merged a single vertex ``(v,)``. A rung neither of whose vertices is left (the pole of
        a pseudo-quad that was its only face) is skipped, and a strip none of whose rungs left
        a vertex is absent. :meth:`restoring_polyedge` says when adding a strip along one
        gives the input back.

        Raises
        ------
        PolyedgeError
            If the deletion has no valid result mesh.
        """
        if self.mesh is None:
            raise PolyedgeError(f"the deletion has no result mesh: {self.reason}")
        vmap = self.vertex_map
        out: dict[int, Polyedge] = {}
        for s, rungs in self.rungs.items():
            # the two ends of a rung merge, so both are left or neither is
            kept = [vmap.get(a) for a, _b in rungs]
            path: list[int] = []
            for v in kept:
                if v is not None and (not path or path[-1] != v):
                    path.append(v)
            if not path:
                continue
            closed = self.closed[s]
            if closed and len(path) > 1 and path[0] != path[-1]:
                path.append(path[0])
            if len(set(path)) == 1:
                out[s] = (path[0],)
                continue
            marks = (
                (False, False)
                if closed
                else tuple(
                    end == POLE and v is not None
                    for end, v in zip(self.ends[s], (kept[0], kept[-1]), strict=True)
                )
            )
            out[s] = PolyedgeParts(tuple(path), closed, marks).encode()  # type: ignore[arg-type]
        return out

    def restoring_polyedge(self) -> Polyedge:
        """Return the polyedge along which :func:`~grammar_evo.grammar.addition.add_strip`
        undoes this deletion of one strip: the strip's entry in :attr:`polyedges`.

        The addition rule cannot give back

        * a deletion of several strips, or one with collateral deletions (one addition adds one
          strip), or one that changed the boundaries or the Euler characteristic;
        * a strip that turns around a pole: one that crosses a pseudo-quad ``(a, b, p, p)``
          from ``(b, p)`` to ``(p, a)`` (its two rungs there share the pole);
        * a strip that runs along itself: two of its faces share an edge that is a rung of
          neither.

        In every other case adding a strip along the polyedge gives a mesh isomorphic to the
        input (a property test checks it on random meshes and the COMPAS examples).

        Returns
        -------
        tuple of int
            The polyedge, in the vertices of ``mesh``.

        Raises
        ------
        PolyedgeError
            In each of the cases above, naming the strip and the face, edge or vertex at fault.
        """
        polyedges = self.polyedges  # raises when there is no result mesh
        if len(self.strips) != 1 or self.collateral:
            raise PolyedgeError(
                f"deleting strips {sorted(self.strips)} (collateral {sorted(self.collateral)}) "
                "is not undone by one addition: only the deletion of one strip with no "
                "collateral deletion is"
            )
        (s,) = self.strips
        if self.boundaries_changed or self.euler_changed:
            raise PolyedgeError(
                f"deleting strip {s} changed the boundaries or the Euler "
                "characteristic: an addition does not change them back"
            )
        _check_addable(self.source, s)
        return polyedges[s]


def _check_addable(mesh: QuadMesh, s: int) -> None:
    """Raise PolyedgeError if strip ``s`` of ``mesh`` turns around a pole or runs along
    itself."""
    strip = mesh.strips[s]
    rung_edges = {frozenset(r) for r in strip.rungs}
    sides: dict[frozenset[int], int] = {}
    for f, d in zip(strip.faces, strip.directions, strict=True):
        face = mesh.faces[f]
        if d == 1 and face[2] == face[3]:
            raise PolyedgeError(
                f"strip {s} turns around the pole {face[2]} in face {f}: an "
                "addition does not make a strip turn"
            )
        for pos in (d + 1, (d + 3) % 4):
            edge = frozenset((face[pos], face[(pos + 1) % 4]))
            if len(edge) == 2 and edge not in rung_edges:
                other = sides.setdefault(edge, f)
                if other != f:
                    raise PolyedgeError(
                        f"strip {s} runs along itself: its faces {other} and "
                        f"{f} share the side edge {tuple(sorted(edge))}"
                    )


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

    Examples
    --------
    >>> result = ge.delete_strips(ge.grid(3, 2), [0])
    >>> result.valid, result.collateral, ge.is_isomorphic(result.mesh, ge.grid(2, 2))
    (True, frozenset(), True)
    >>> ge.delete_strips(ge.grid(1, 1), [0]).reason
    'empty mesh: every face was deleted'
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
    root = least_members(mesh.n_vertices, rungs)

    new_faces = []
    face_map = []
    for fi, f in enumerate(mesh.faces):
        if fi in gone_faces:
            continue
        a, b, c, d = f
        g = (root[a], root[b], root[c], root[d])
        # a face with no merged corner stays as it is, already normalised
        merged = f if g == f else _collapse_face(g)
        if merged is not None:
            new_faces.append(merged)
            face_map.append(fi)
    crossed = set(chain.from_iterable(map(structure.face_strips.__getitem__, face_map)))
    collateral = frozenset(range(len(structure.strips))) - crossed - deleted

    corners = np.fromiter(
        chain.from_iterable(new_faces), dtype=np.int64, count=4 * len(new_faces)
    ).reshape(-1, 4)
    used = np.zeros(mesh.n_vertices, dtype=bool)
    used[corners] = True
    index = np.cumsum(used) - 1
    faces = tuple(map(tuple, index[corners].tolist()))
    root_array = np.array(root)
    alive = used[root_array]
    vertex_map = dict(
        zip(np.flatnonzero(alive).tolist(), index[root_array[alive]].tolist(), strict=True)
    )
    xyz = _merged_positions(mesh, root, rungs, used, index)

    reason = None
    result = None
    if not faces:
        reason = "empty mesh: every face was deleted"
    else:
        try:
            result = QuadMesh._from_normalised(xyz, faces)
        except MeshError as err:
            reason = str(err)
    gone = sorted(deleted | collateral)
    return Deletion(
        mesh=result,
        source=mesh,
        strips=deleted,
        collateral=collateral,
        vertex_map=vertex_map,
        face_map=tuple(face_map),
        boundaries_changed=result is not None and result.n_boundaries != mesh.n_boundaries,
        euler_changed=result is not None
        and result.euler_characteristic != mesh.euler_characteristic,
        reason=reason,
        rungs={s: structure.strips[s].rungs for s in gone},
        closed={s: structure.strips[s].closed for s in gone},
        ends={s: structure.strips[s].ends for s in gone},
    )


def _merged_positions(
    mesh: QuadMesh,
    root: list[int],
    rungs: list[tuple[int, int]],
    used: np.ndarray,
    index: np.ndarray,
) -> np.ndarray:
    """Place each merged vertex at the mean of its members of highest priority (boundary
    corners, then boundary vertices, then interior singularities, then the others), so that
    boundary corners and the boundary keep their shape; a vertex merged with no other stays."""
    xyz = mesh.vertices[used]
    if not rungs:
        return xyz
    members = np.unique(np.asarray(rungs, dtype=np.int64))  # only rung vertices merge
    classes = np.asarray(root, dtype=np.int64)[members]
    size = np.bincount(classes, minlength=mesh.n_vertices)
    keep = (size[classes] > 1) & used[classes]
    members, classes = members[keep], classes[keep]
    if not len(members):
        return xyz
    rank = _merge_ranks(mesh)[members]
    best = np.full(mesh.n_vertices, -1, dtype=np.int64)
    np.maximum.at(best, classes, rank)
    top = rank == best[classes]
    members, classes = members[top], classes[top]
    # the members add up one by one in vertex order from -0.0 (-0.0 + t is t, even for
    # t = -0.0), as numpy's mean over them does: np.add.at adds in the order given
    total = np.full((mesh.n_vertices, 3), -0.0)
    np.add.at(total, classes, mesh.vertices[members])
    count = np.bincount(classes, minlength=mesh.n_vertices)
    merged = np.unique(classes)
    xyz[index[merged]] = total[merged] / count[merged, None]
    return xyz


def _merge_ranks(mesh: QuadMesh) -> np.ndarray:
    """Each vertex's priority in a merge: 3 for a boundary corner (boundary valence not 3),
    2 for another boundary vertex, 1 for an interior singularity, 0 for the others."""
    for ref, rank in _RANKS:
        if ref() is mesh:
            return rank
    valence = np.asarray(mesh.valences, dtype=np.int64)
    rank = np.zeros(mesh.n_vertices, dtype=np.int64)
    rank[list(mesh.singularities)] = 1
    boundary = np.fromiter(mesh.boundary_vertices, dtype=np.int64)
    rank[boundary] = np.where(valence[boundary] != 3, 3, 2)
    _RANKS.append((weakref.ref(mesh), rank))
    return rank


# the ranks of the last meshes strips were deleted from, while they live (a design space
# deletes from its supermesh at every decoding); only a few, so meshes held by the thousands
# keep none
_RANKS: deque[tuple[weakref.ref, np.ndarray]] = deque(maxlen=2)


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
