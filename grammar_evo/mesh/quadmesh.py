"""The coarse quad mesh: an immutable value with topological queries.

A face is a 4-tuple of vertex indices in counter-clockwise order. A pseudo-quad, a face that
looks like a triangle but behaves like a quad, is stored as ``(a, b, p, p)``: ``p`` is a pole and
``(p, p)`` is the degenerate edge where strips end.
"""

from __future__ import annotations

import operator
from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from grammar_evo.errors import MeshError
from grammar_evo.mesh.topology import Edge, Face, Topology, half_edges

if TYPE_CHECKING:
    from grammar_evo.mesh.strips import StripStructure

__all__ = ["Edge", "Face", "QuadMesh", "face_cycle", "mesh_defect", "normalise_face"]


def _corner(value, face: Sequence, index: int, what: str = "vertex index") -> int:
    """A face's vertex index as an int: an integer, or a float that is exactly one (2.0, as a
    float array of faces holds it); 2.7, NaN, True or "2" are refused, never truncated."""
    if not isinstance(value, bool | np.bool_):
        try:
            return operator.index(value)
        except TypeError:
            if isinstance(value, float | np.floating) and float(value).is_integer():
                return int(value)
    raise MeshError(f"face {index} {tuple(face)}: {what} {value!r} is not an integer")


def normalise_face(face: Sequence[int], index: int) -> Face:
    """Return the face as a quad or as a pseudo-quad rotated to ``(a, b, p, p)``.

    Raises
    ------
    MeshError
        If the face has not four corners, a corner is not an integer (see :class:`QuadMesh`)
        or the face is more degenerate than a pseudo-quad.
    """
    if len(face) != 4:
        raise MeshError(f"face {index} {tuple(face)} has {len(face)} vertices, not 4")
    a, b, c, d = (_corner(v, face, index) for v in face)
    f = (a, b, c, d)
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


def successor_loops(successor: Mapping[int, int]) -> tuple[tuple[int, ...], ...]:
    """Return the cycles of ``successor``, a permutation of its keys (a boundary vertex → the
    next one along the boundary), each starting at its least element, sorted by it: the one
    walk along boundary loops, of coarse and dense meshes alike.

    Raises
    ------
    KeyError
        If a value of ``successor`` is not one of its keys.
    """
    loops = []
    seen: set[int] = set()
    for start in sorted(successor):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        v = successor[start]
        while v != start:
            loop.append(v)
            seen.add(v)
            v = successor[v]
        loops.append(tuple(loop))
    return tuple(loops)


class QuadMesh:
    """An immutable coarse quad mesh of genus 0, validated on construction.

    Parameters
    ----------
    vertices : array_like, shape (n, 3) or (n, 2)
        Vertex positions (a missing z is 0).
    faces : iterable of 4-sequences
        Faces as vertex indices, counter-clockwise; pseudo-quads as ``(a, b, p, p)`` in any
        rotation. An index is an integer; a float is taken only when it is exactly integral
        (2.0, as faces read into a float array are), never truncated (2.7 is an error).

    Raises
    ------
    MeshError
        If a face is neither a quad nor a pseudo-quad, a vertex index is not an integer or out
        of range, an edge has more than two faces, orientation is inconsistent, a vertex is
        isolated or non-manifold, the mesh is disconnected or its genus is not 0.

    Examples
    --------
    >>> quad = ge.QuadMesh([(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 1, 2, 3)])
    >>> quad.n_faces, quad.n_strips, quad.vertices[2].tolist()
    (1, 2, [1.0, 1.0, 0.0])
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
    def _from_normalised(
        cls, xyz: np.ndarray, faces: tuple[Face, ...], trusted: bool = False
    ) -> QuadMesh:
        """Return a mesh of finite (n, 3) float positions, taken over, and faces normalised
        already (tuples of ints), as the rules make them; raise MeshError as the constructor,
        whose topology checks it runs, unless ``trusted`` (faces known to make a valid mesh)."""
        mesh = object.__new__(cls)
        xyz.flags.writeable = False
        mesh._vertices = xyz
        mesh._faces = faces
        if trusted:
            mesh.__dict__["_topology"] = half_edges(faces, len(xyz), check=False)
        else:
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
            If a triangle has no pole in ``face_pole`` or its pole is not one of its corners,
            or a vertex index or pole is not an integer.
        """
        quads = []
        for i, corners in enumerate(faces):
            face = tuple(_corner(v, corners, i) for v in corners)
            if len(face) == 3:
                if i not in face_pole:
                    raise MeshError(f"triangle face {i} {face} has no pole in face_pole")
                pole = _corner(face_pole[i], face, i, "pole")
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
    def _topology(self) -> Topology:
        """The half-edge arrays, which validation stores (rebuilt for a mesh unpickled
        without them)."""
        self._validate()
        return self.__dict__["_topology"]

    @cached_property
    def halfedges(self) -> dict[Edge, tuple[int, int]]:
        """Map a directed edge ``(u, v)`` to ``(face, position)`` of ``u`` in the 4-tuple face.

        Degenerate pole edges ``(p, p)`` are not half-edges.
        """
        return dict(
            zip(
                self._directed(self._topology.ids),
                [divmod(h, 4) for h in self._topology.ids.tolist()],
                strict=True,
            )
        )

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
        return successor_loops({u: v for (u, v) in self.boundary_halfedges})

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
        """The strip structure of the mesh (see :mod:`grammar_evo.mesh.strips`)."""
        from grammar_evo.mesh.strips import find_strips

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
        """Build the half-edge arrays and check the mesh with them (see
        :func:`grammar_evo.mesh.topology.half_edges`), then check the genus."""
        self.__dict__["_topology"] = half_edges(self._faces, self.n_vertices)
        if self.genus != 0:
            raise MeshError(
                f"genus {self.genus} (Euler characteristic {self.euler_characteristic}, "
                f"{self.n_boundaries} boundaries): only genus-0 meshes are supported"
            )
