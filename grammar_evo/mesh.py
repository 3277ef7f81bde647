"""The coarse quad mesh: an immutable value with topological queries.

A face is a 4-tuple of vertex indices in counter-clockwise order. A pseudo-quad, a face that
looks like a triangle but behaves like a quad, is stored as ``(a, b, p, p)``: ``p`` is a pole and
``(p, p)`` is the degenerate edge where strips end.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from grammar_evo.errors import MeshError

if TYPE_CHECKING:
    from grammar_evo.strips import StripStructure

Edge = tuple[int, int]
Face = tuple[int, int, int, int]


def normalise_face(face: Sequence[int], index: int) -> Face:
    """Return the face as a quad or as a pseudo-quad rotated to ``(a, b, p, p)``.

    Raises
    ------
    MeshError
        If the face has not four corners or is more degenerate than a pseudo-quad.
    """
    if len(face) != 4:
        raise MeshError(f"face {index} {tuple(face)} has {len(face)} vertices, not 4")
    f = tuple(int(v) for v in face)
    distinct = len(set(f))
    if distinct == 4:
        return f  # type: ignore[return-value]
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

    __slots__ = ("_vertices", "_faces", "__dict__")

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
    def halfedges(self) -> dict[Edge, tuple[int, int]]:
        """Map a directed edge ``(u, v)`` to ``(face, position)`` of ``u`` in the 4-tuple face.

        Degenerate pole edges ``(p, p)`` are not half-edges.
        """
        he: dict[Edge, tuple[int, int]] = {}
        for fi, f in enumerate(self._faces):
            for i in range(4):
                u, v = f[i], f[(i + 1) % 4]
                if u != v:
                    he[(u, v)] = (fi, i)
        return he

    @cached_property
    def _prev_corner(self) -> dict[Edge, int]:
        """Map half-edge ``(v, u)`` of a face to the corner of that face before ``v``."""
        prev: dict[Edge, int] = {}
        for c in self.cycles:
            k = len(c)
            for i in range(k):
                prev[(c[i], c[(i + 1) % k])] = c[i - 1]
        return prev

    # ------------------------------------------------------------------ edges, boundaries
    @cached_property
    def edges(self) -> tuple[Edge, ...]:
        """Undirected edges ``(u, v)`` with ``u < v``, sorted."""
        return tuple(sorted({(u, v) if u < v else (v, u) for (u, v) in self.halfedges}))

    @cached_property
    def boundary_halfedges(self) -> frozenset[Edge]:
        """Directed edges with a face on their left and none on their right."""
        he = self.halfedges
        return frozenset(e for e in he if (e[1], e[0]) not in he)

    @cached_property
    def boundary_edges(self) -> frozenset[Edge]:
        """Undirected boundary edges ``(u, v)`` with ``u < v``."""
        return frozenset((u, v) if u < v else (v, u) for (u, v) in self.boundary_halfedges)

    @cached_property
    def boundary_vertices(self) -> frozenset[int]:
        return frozenset(u for (u, _) in self.boundary_halfedges)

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
        return self.n_vertices - len(self.edges) + self.n_faces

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
        return len(self._fans[v][0])

    @cached_property
    def valences(self) -> tuple[int, ...]:
        return tuple(len(self._fans[v][0]) for v in range(self.n_vertices))

    @cached_property
    def _fans(self) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]:
        """Ordered (neighbours, faces) of every vertex; validated as one fan each."""
        he = self.halfedges
        prev = self._prev_corner
        out: dict[int, list[int]] = {}
        for (u, v) in he:
            out.setdefault(u, []).append(v)
        # the fan of a boundary vertex v starts at the outgoing half-edge v->u with no u->v
        bstart: dict[int, int] = {}
        for (u, v) in he:
            if (v, u) not in he:
                if u in bstart:
                    raise MeshError(
                        f"vertex {u} is non-manifold: several fans of faces meet there"
                    )
                bstart[u] = v
        fans = []
        for v in range(self.n_vertices):
            outs = out.get(v)
            if not outs:
                raise MeshError(f"vertex {v} belongs to no face")
            u = bstart.get(v, outs[0])
            first = u
            nbrs = [u]
            fcs = []
            while True:
                face = he[(v, u)][0]
                fcs.append(face)
                w = prev[(v, u)]
                if (v, w) not in he:
                    nbrs.append(w)
                    break
                if w == first:
                    break
                nbrs.append(w)
                u = w
                if len(fcs) > len(outs):
                    raise MeshError(f"vertex {v} is non-manifold: its faces do not form a fan")
            if len(fcs) != len(outs):
                raise MeshError(
                    f"vertex {v} is non-manifold: {len(outs)} faces touch it but only "
                    f"{len(fcs)} form a fan"
                )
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
        # the topology caches carry over: they never depend on positions
        for name in ("cycles", "halfedges", "_prev_corner", "edges", "boundary_halfedges",
                     "boundary_edges", "boundary_vertices", "boundaries", "_fans", "valences",
                     "poles", "singularities", "strips"):
            if name in self.__dict__:
                new.__dict__[name] = self.__dict__[name]
        return new

    def __repr__(self) -> str:
        return (
            f"QuadMesh({self.n_vertices} vertices, {self.n_faces} faces, "
            f"{len(self.poles)} poles, {self.n_boundaries} boundaries)"
        )

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        n = self.n_vertices
        for fi, f in enumerate(self._faces):
            for v in f:
                if not 0 <= v < n:
                    raise MeshError(
                        f"face {fi} {f} has vertex index {v} out of range ({n} vertices)"
                    )
        seen: dict[Edge, int] = {}
        undirected: dict[Edge, list[int]] = {}
        for fi, c in enumerate(self.cycles):
            k = len(c)
            for i in range(k):
                u, v = c[i], c[(i + 1) % k]
                key = (u, v) if u < v else (v, u)
                undirected.setdefault(key, []).append(fi)
                if (u, v) in seen:
                    other = seen[(u, v)]
                    faces_of = undirected[key]
                    if len(faces_of) > 2:
                        raise MeshError(f"edge {key} is shared by faces {tuple(faces_of)}")
                    raise MeshError(
                        f"inconsistent orientation: faces {other} and {fi} both run along "
                        f"edge {u}->{v}"
                    )
                seen[(u, v)] = fi
        for key, fs in undirected.items():
            if len(fs) > 2:
                raise MeshError(f"edge {key} is shared by faces {tuple(fs)}")
        if not self._faces:
            raise MeshError("mesh has no faces")
        self._fans  # noqa: B018 - raises for isolated and non-manifold vertices
        self._check_connected(undirected)
        if self.genus != 0:
            raise MeshError(
                f"genus {self.genus} (Euler characteristic {self.euler_characteristic}, "
                f"{self.n_boundaries} boundaries): only genus-0 meshes are supported"
            )

    def _check_connected(self, undirected: dict[Edge, list[int]]) -> None:
        parent = list(range(self.n_faces))

        def find(x: int) -> int:
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        for fs in undirected.values():
            if len(fs) == 2:
                a, b = find(fs[0]), find(fs[1])
                if a != b:
                    parent[a] = b
        roots = {find(f) for f in range(self.n_faces)}
        if len(roots) > 1:
            firsts = sorted(min(f for f in range(self.n_faces) if find(f) == r) for r in roots)
            raise MeshError(
                f"mesh is disconnected: {len(roots)} pieces (containing faces "
                f"{', '.join(map(str, firsts))})"
            )
