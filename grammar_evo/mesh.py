"""The coarse quad mesh: an immutable value with topological queries.

A face is a 4-tuple of vertex indices in counter-clockwise order. A pseudo-quad, a face that
looks like a triangle but behaves like a quad, is stored as ``(a, b, p, p)``: ``p`` is a pole and
``(p, p)`` is the degenerate edge where strips end.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from itertools import chain
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from grammar_evo.errors import MeshError

if TYPE_CHECKING:
    from grammar_evo.strips import StripStructure

Edge = tuple[int, int]
Face = tuple[int, int, int, int]

# slot 4 f + i is the half-edge from corner i of face f to the next corner
_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])


class _Topology(NamedTuple):
    """Half-edge arrays over the 4 slots of each face (the pole slot 2 of a pseudo-quad is
    no half-edge): what validation computes and the lazy topological queries read."""

    src: np.ndarray  # slot -> its first vertex
    dst: np.ndarray  # slot -> its second vertex
    prev: np.ndarray  # slot -> the corner of its face before its first vertex
    twin: np.ndarray  # slot -> the opposite half-edge's slot, -1 on the boundary
    rot: np.ndarray  # slot -> the next half-edge out of its first vertex, -1 at a fan's end
    ids: np.ndarray  # the slots that are half-edges, ascending
    boundary: np.ndarray  # the boundary slots, ascending
    degree: np.ndarray  # vertex -> faces around it
    start: np.ndarray  # vertex -> the slot its fan starts from


# up to this many faces plain walks check fans and connectivity faster than array passes
_SMALL = 24


def _walks_cover(t: _Topology, m: int) -> bool:
    """Whether each vertex's fan, walked from its start, covers all its faces and a walk
    across edges from face 0 reaches all ``m`` faces; False leaves the culprit to the array
    checks."""
    rot, twin = t.rot.tolist(), t.twin.tolist()
    for h0, degree in zip(t.start.tolist(), t.degree.tolist(), strict=True):
        if not degree:
            return False
        h, covered = rot[h0], 1
        while h >= 0 and h != h0:
            h, covered = rot[h], covered + 1
        if covered != degree:
            return False
    seen, todo = {0}, [0]
    while todo:
        f = todo.pop()
        for g in twin[4 * f: 4 * f + 4]:
            if g >= 0 and g >> 2 not in seen:
                seen.add(g >> 2)
                todo.append(g >> 2)
    return len(seen) == m


def normalise_face(face: Sequence[int], index: int) -> Face:
    """Return the face as a quad or as a pseudo-quad rotated to ``(a, b, p, p)``.

    Raises
    ------
    MeshError
        If the face has not four corners or is more degenerate than a pseudo-quad.
    """
    if len(face) != 4:
        raise MeshError(f"face {index} {tuple(face)} has {len(face)} vertices, not 4")
    a, b, c, d = face
    f = (int(a), int(b), int(c), int(d))
    distinct = len(set(f))
    if distinct == 4:
        return f
    if distinct == 3:
        for i in range(4):
            if f[i] == f[(i + 1) % 4]:
                # the doubled vertex goes to positions 2 and 3
                r = (i + 2) % 4
                return (f[r], f[(r + 1) % 4], f[(r + 2) % 4], f[(r + 3) % 4])  # type: ignore[return-value]
    raise MeshError(f"face {index} {f} is neither a quad nor a pseudo-quad (a, b, p, p)")


def mesh_defect(vertices: np.ndarray | Sequence, faces: Iterable[Sequence[int]]) -> str | None:
    """Return why ``(vertices, faces)`` is not a valid manifold genus-0 quad mesh, or None."""
    try:
        QuadMesh(vertices, faces)
    except MeshError as err:
        return str(err)
    return None


def face_cycle(face: Face) -> tuple[int, ...]:
    """Return the distinct corners of a face in order (3 for a pseudo-quad, else 4)."""
    return face[:3] if face[2] == face[3] else face


class QuadMesh:
    """An immutable coarse quad mesh of genus 0, validated on construction.

    Parameters
    ----------
    vertices : array_like, shape (n, 3) or (n, 2)
        Vertex positions (a missing z is 0).
    faces : iterable of 4-sequences
        Faces as vertex indices, counter-clockwise; pseudo-quads as ``(a, b, p, p)`` in any
        rotation.

    Raises
    ------
    MeshError
        If a face is neither a quad nor a pseudo-quad, a vertex index is out of range, an edge
        has more than two faces, orientation is inconsistent, a vertex is isolated or
        non-manifold, the mesh is disconnected or its genus is not 0.
    """

    __slots__ = ("_vertices", "_faces", "__dict__", "__weakref__")

    def __init__(self, vertices: np.ndarray | Sequence, faces: Iterable[Sequence[int]]):
        xyz = np.array(vertices, dtype=float)
        if xyz.ndim != 2 or xyz.shape[1] not in (2, 3):
            raise MeshError(f"vertices must be an (n, 3) array, got shape {xyz.shape}")
        if xyz.shape[1] == 2:
            xyz = np.column_stack([xyz, np.zeros(len(xyz))])
        if not np.all(np.isfinite(xyz)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(xyz), axis=1))[0])
            raise MeshError(f"vertex {bad} has a non-finite position {xyz[bad].tolist()}")
        xyz.flags.writeable = False
        self._vertices = xyz
        self._faces = tuple(normalise_face(f, i) for i, f in enumerate(faces))
        self._validate()

    @classmethod
    def _from_normalised(cls, xyz: np.ndarray, faces: tuple[Face, ...]) -> QuadMesh:
        """Return a mesh of finite (n, 3) float positions, taken over, and faces normalised
        already (tuples of ints), as the rules make them; raise MeshError as the constructor,
        whose topology checks it runs."""
        mesh = object.__new__(cls)
        xyz.flags.writeable = False
        mesh._vertices = xyz
        mesh._faces = faces
        mesh._validate()
        return mesh

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_triangles(
        cls,
        vertices: np.ndarray | Sequence,
        faces: Iterable[Sequence[int]],
        face_pole: Mapping[int, int],
    ) -> QuadMesh:
        """Build a mesh from quads and triangles, each triangle's pole given by ``face_pole``.

        Raises
        ------
        MeshError
            If a triangle has no pole in ``face_pole`` or its pole is not one of its corners.
        """
        quads = []
        for i, face in enumerate(faces):
            face = tuple(int(v) for v in face)
            if len(face) == 3:
                if i not in face_pole:
                    raise MeshError(f"triangle face {i} {face} has no pole in face_pole")
                pole = int(face_pole[i])
                if pole not in face:
                    raise MeshError(f"face {i} {face}: its pole {pole} is not one of its corners")
                k = face.index(pole)
                a, b = face[(k + 1) % 3], face[(k + 2) % 3]
                quads.append((a, b, pole, pole))
            else:
                quads.append(face)
        return cls(vertices, quads)

    # ------------------------------------------------------------------ raw data
    @property
    def vertices(self) -> np.ndarray:
        """Vertex positions, a read-only (n, 3) array."""
        return self._vertices

    @property
    def faces(self) -> tuple[Face, ...]:
        """Faces as 4-tuples; pseudo-quads as ``(a, b, p, p)``."""
        return self._faces

    @property
    def n_vertices(self) -> int:
        return len(self._vertices)

    @property
    def n_faces(self) -> int:
        return len(self._faces)

    @cached_property
    def cycles(self) -> tuple[tuple[int, ...], ...]:
        """Distinct corners of each face in order (triangles for pseudo-quads)."""
        return tuple(face_cycle(f) for f in self._faces)

    # ------------------------------------------------------------------ half-edges
    @cached_property
    def _topology(self) -> _Topology:
        """The half-edge arrays, which validation stores (rebuilt for a mesh unpickled
        without them)."""
        self._validate()
        return self.__dict__["_topology"]

    @cached_property
    def halfedges(self) -> dict[Edge, tuple[int, int]]:
        """Map a directed edge ``(u, v)`` to ``(face, position)`` of ``u`` in the 4-tuple face.

        Degenerate pole edges ``(p, p)`` are not half-edges.
        """
        return dict(zip(self._directed(self._topology.ids),
                        [divmod(h, 4) for h in self._topology.ids.tolist()], strict=True))

    @cached_property
    def _prev_corner(self) -> dict[Edge, int]:
        """Map half-edge ``(v, u)`` of a face to the corner of that face before ``v``."""
        t = self._topology
        return dict(zip(self._directed(t.ids), t.prev[t.ids].tolist(), strict=True))

    def _directed(self, slots: np.ndarray) -> list[Edge]:
        """The half-edges ``(u, v)`` in some slots."""
        t = self._topology
        return list(zip(t.src[slots].tolist(), t.dst[slots].tolist(), strict=True))

    # ------------------------------------------------------------------ edges, boundaries
    @cached_property
    def edges(self) -> tuple[Edge, ...]:
        """Undirected edges ``(u, v)`` with ``u < v``, sorted."""
        t = self._topology
        # an inner edge once, as its half-edge going up; a boundary edge as it is
        u, v = t.src[t.ids], t.dst[t.ids]
        once = (u < v) | (t.twin[t.ids] < 0)
        u, v = u[once], v[once]
        keys = np.sort(np.minimum(u, v) * self.n_vertices + np.maximum(u, v))
        lo, hi = np.divmod(keys, self.n_vertices)
        return tuple(zip(lo.tolist(), hi.tolist(), strict=True))

    @cached_property
    def boundary_halfedges(self) -> frozenset[Edge]:
        """Directed edges with a face on their left and none on their right."""
        return frozenset(self._directed(self._topology.boundary))

    @cached_property
    def boundary_edges(self) -> frozenset[Edge]:
        """Undirected boundary edges ``(u, v)`` with ``u < v``."""
        return frozenset((u, v) if u < v else (v, u) for (u, v) in self.boundary_halfedges)

    @cached_property
    def boundary_vertices(self) -> frozenset[int]:
        return frozenset(self._topology.src[self._topology.boundary].tolist())

    @cached_property
    def boundaries(self) -> tuple[tuple[int, ...], ...]:
        """Boundary loops as vertex cycles, in face orientation, each starting at its least
        vertex, sorted by that vertex."""
        nxt = {u: v for (u, v) in self.boundary_halfedges}
        loops = []
        seen: set[int] = set()
        for start in sorted(nxt):
            if start in seen:
                continue
            loop = [start]
            seen.add(start)
            v = nxt[start]
            while v != start:
                loop.append(v)
                seen.add(v)
                v = nxt[v]
            loops.append(tuple(loop))
        return tuple(loops)

    @property
    def n_boundaries(self) -> int:
        return len(self.boundaries)

    @property
    def euler_characteristic(self) -> int:
        """V - E + F, pseudo-quads counting as triangles (their pole edge is no edge)."""
        t = self._topology
        # every edge has one half-edge, two when it is interior
        return self.n_vertices - (len(t.ids) + len(t.boundary)) // 2 + self.n_faces

    @property
    def genus(self) -> int:
        """Genus from chi = 2 - 2g - b."""
        return (2 - self.n_boundaries - self.euler_characteristic) // 2

    # ------------------------------------------------------------------ vertices
    def vertex_neighbours(self, v: int) -> tuple[int, ...]:
        """Neighbours of ``v`` in counter-clockwise order (from the boundary for a boundary
        vertex)."""
        return self._fans[v][0]

    def vertex_faces(self, v: int) -> tuple[int, ...]:
        """Faces around ``v`` in counter-clockwise order; face i lies between neighbours i and
        i + 1."""
        return self._fans[v][1]

    def valence(self, v: int) -> int:
        return self.valences[v]

    @cached_property
    def valences(self) -> tuple[int, ...]:
        # a fan of k faces has k neighbours around an interior vertex, k + 1 on the boundary
        t = self._topology
        return tuple((t.degree + (t.twin[t.start] < 0)).tolist())

    @cached_property
    def _fans(self) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]:
        """Ordered (neighbours, faces) of every vertex (validation checked each is one fan)."""
        t = self._topology
        dst, prev, rot = t.dst.tolist(), t.prev.tolist(), t.rot.tolist()
        fans = []
        for h0 in t.start.tolist():
            nbrs = [dst[h0]]
            fcs = [h0 >> 2]
            h = h0
            while True:
                r = rot[h]
                if r < 0:  # the fan ends on the boundary at the last face's previous corner
                    nbrs.append(prev[h])
                    break
                if r == h0:
                    break
                nbrs.append(dst[r])
                fcs.append(r >> 2)
                h = r
            fans.append((tuple(nbrs), tuple(fcs)))
        return tuple(fans)

    @cached_property
    def poles(self) -> frozenset[int]:
        """Vertices doubled in a pseudo-quad."""
        return frozenset(f[2] for f in self._faces if f[2] == f[3])

    @cached_property
    def singularities(self) -> tuple[int, ...]:
        """Singular vertices: interior valence != 4, boundary valence != 3, or poles."""
        bnd = self.boundary_vertices
        poles = self.poles
        val = self.valences
        return tuple(
            v
            for v in range(self.n_vertices)
            if v in poles or (val[v] != 3 if v in bnd else val[v] != 4)
        )

    def singularity_signature(self, v: int) -> tuple[int, bool, bool]:
        """``(valence, on boundary, is pole)`` of a vertex."""
        return (self.valences[v], v in self.boundary_vertices, v in self.poles)

    # ------------------------------------------------------------------ strips
    @cached_property
    def strips(self) -> StripStructure:
        """The strip structure of the mesh (see :mod:`grammar_evo.strips`)."""
        from grammar_evo.strips import find_strips

        return find_strips(self)

    @property
    def n_strips(self) -> int:
        return len(self.strips.strips)

    # ------------------------------------------------------------------ misc
    def with_vertices(self, vertices: np.ndarray) -> QuadMesh:
        """Return the same topology with other vertex positions."""
        xyz = np.array(vertices, dtype=float)
        if xyz.shape != self._vertices.shape:
            raise MeshError(f"vertices must have shape {self._vertices.shape}, got {xyz.shape}")
        xyz.flags.writeable = False
        new = object.__new__(QuadMesh)
        new._vertices = xyz
        new._faces = self._faces
        # the caches carry over: all of them are topological, none depends on positions
        new.__dict__.update(self.__dict__)
        return new

    def __repr__(self) -> str:
        return (
            f"QuadMesh({self.n_vertices} vertices, {self.n_faces} faces, "
            f"{len(self.poles)} poles, {self.n_boundaries} boundaries)"
        )

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        """Build the half-edge arrays and check the mesh with them, raising the first defect
        in a fixed order: vertex range, orientation and edges, fans, connectivity, genus."""
        faces, n, m = self._faces, self.n_vertices, len(self._faces)
        if not faces:
            raise MeshError("mesh has no faces")
        try:
            f = np.fromiter(chain.from_iterable(faces), dtype=np.int64, count=4 * m)
            # read as unsigned, a negative index is too large as well
            in_range = np.maximum.reduce(f.view(np.uint64)) < n
        except OverflowError:  # an index too large for the array is out of range too
            in_range = False
        if not in_range:
            for fi, face in enumerate(faces):
                for v in face:
                    if not 0 <= v < n:
                        raise MeshError(
                            f"face {fi} {face} has vertex index {v} out of range ({n} vertices)"
                        )
        f = f.reshape(m, 4)
        pseudo = (f[:, 2] == f[:, 3]).nonzero()[0]
        src, dst, prev = f.ravel(), f[:, _NEXT].ravel(), f[:, _PREV]
        prev[pseudo, 3] = f[pseudo, 1]  # in (a, b, p, p) the corner before p->a is b
        prev = prev.ravel()
        ids = (src != dst).nonzero()[0]
        key = src[ids] * n + dst[ids]
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        if np.count_nonzero(sorted_key[1:] == sorted_key[:-1]):
            self._raise_edge_defect()
        twin_key = dst[ids] * n + src[ids]
        at = np.minimum(np.searchsorted(sorted_key, twin_key), len(ids) - 1)
        twin = np.full(4 * m, -1, dtype=np.int64)
        twin[ids] = np.where(sorted_key[at] == twin_key, ids[order[at]], -1)
        # the next half-edge out of a vertex is the twin of the one into it in the same face
        rot = twin.reshape(m, 4)[:, _PREV]
        rot[pseudo, 3] = twin[4 * pseudo + 1]
        rot[pseudo, 2] = -1
        rot = rot.ravel()
        boundary = ids[twin[ids] < 0]
        if len(boundary) and np.bincount(src[boundary]).max() > 1:
            seen: set[int] = set()
            for u in src[boundary].tolist():
                if u in seen:
                    raise MeshError(f"vertex {u} is non-manifold: several fans of faces meet "
                                    "there")
                seen.add(u)
        degree = np.bincount(src[ids], minlength=n)
        # a fan starts at its boundary half-edge, or else at the vertex's first half-edge
        start = np.full(n, 4 * m, dtype=np.int64)
        np.minimum.at(start, src[ids], ids)
        start[src[boundary]] = boundary
        topology = _Topology(src, dst, prev, twin, rot, ids, boundary, degree, start)
        self.__dict__["_topology"] = topology
        if m > _SMALL or not _walks_cover(topology, m):
            self._check_fans(topology)
            self._check_connected(topology)
        if self.genus != 0:
            raise MeshError(
                f"genus {self.genus} (Euler characteristic {self.euler_characteristic}, "
                f"{self.n_boundaries} boundaries): only genus-0 meshes are supported"
            )

    def _raise_edge_defect(self) -> None:
        """Raise for the first half-edge, in face order, that another face also runs along."""
        seen: dict[Edge, int] = {}
        undirected: dict[Edge, list[int]] = {}
        for fi, c in enumerate(self.cycles):
            for i in range(len(c)):
                u, v = c[i], c[(i + 1) % len(c)]
                key = (u, v) if u < v else (v, u)
                undirected.setdefault(key, []).append(fi)
                if (u, v) in seen:
                    if len(undirected[key]) > 2:
                        raise MeshError(f"edge {key} is shared by faces {tuple(undirected[key])}")
                    raise MeshError(f"inconsistent orientation: faces {seen[(u, v)]} and {fi} "
                                    f"both run along edge {u}->{v}")
                seen[(u, v)] = fi

    def _check_fans(self, t: _Topology) -> None:
        """Raise for the first vertex with no face or whose faces are not one fan.

        Linking the end of each boundary fan to its start makes the rotation around the
        vertices a permutation of the half-edges; each vertex is one fan exactly when the
        permutation has one cycle per vertex. Cycles are labelled by their least half-edge by
        doubling the steps (a cycle is no longer than the degree of its vertex).
        """
        step = np.arange(len(t.src))
        step[t.ids] = t.rot[t.ids]
        ends = t.ids[t.rot[t.ids] < 0]
        step[ends] = t.start[t.src[ends]]
        label = np.arange(len(t.src))
        span, longest = 1, int(t.degree.max())
        while span < longest:
            label = np.minimum(label, label[step])
            step = step[step]
            span *= 2
        # every vertex with a face has at least one cycle
        n = self.n_vertices
        if np.count_nonzero(label[t.ids] == t.ids) == n == np.count_nonzero(t.degree):
            return
        sizes = np.bincount(label[t.ids], minlength=len(t.src))
        for v in range(self.n_vertices):
            if t.degree[v] == 0:
                raise MeshError(f"vertex {v} belongs to no face")
            fan = int(sizes[label[t.start[v]]])
            if fan != t.degree[v]:
                raise MeshError(f"vertex {v} is non-manifold: {t.degree[v]} faces touch it but "
                                f"only {fan} form a fan")

    def _check_connected(self, t: _Topology) -> None:
        """Raise if the faces are not connected through edges.

        Labels start as the faces themselves; each round, across every edge with two labels,
        the larger label's face takes the smaller, then each face takes its label's label.
        Labels only decrease within a piece, every round changes one until all edges agree,
        and then the label of every face is the least face of its piece.
        """
        inner = t.ids[t.twin[t.ids] > t.ids]
        a, b = inner >> 2, t.twin[inner] >> 2
        label = np.arange(self.n_faces)
        while True:
            la, lb = label[a], label[b]
            if not np.count_nonzero(la != lb):
                break
            np.minimum.at(label, np.maximum(la, lb), np.minimum(la, lb))
            label = label[label]
        pieces = np.flatnonzero(label == np.arange(self.n_faces))
        if len(pieces) > 1:
            raise MeshError(
                f"mesh is disconnected: {len(pieces)} pieces (containing faces "
                f"{', '.join(map(str, pieces.tolist()))})"
            )
