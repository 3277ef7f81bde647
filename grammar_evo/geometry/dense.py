"""The dense mesh: an immutable array-based polygon mesh of quads and triangles.

A dense mesh is what a coarse :class:`~grammar_evo.mesh.quadmesh.QuadMesh` becomes once
densified: the pattern that is relaxed, form-found, planarised and analysed. It is a plain
value of numpy arrays, built for vectorised geometry, not a ``QuadMesh``.

Faces are rows of an ``(F, 4)`` integer array in counter-clockwise order; a triangle is stored
as ``(a, b, c, c)``, its last corner repeated, like the core's pseudo-quads. With that padding
the diagonal formula of a quad's vector area, ``(v2 - v0) × (v3 - v1) / 2``, is also exact for
triangles.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from grammar_evo.errors import MeshError
from grammar_evo.linalg.ordering import rcm_order
from grammar_evo.mesh.quadmesh import successor_loops

_TOPOLOGY_CACHES = (
    "is_triangle",
    "corner_count",
    "edges",
    "edge_faces",
    "boundary_edges",
    "boundary_loops",
    "boundary_vertices",
    "boundary_mask",
    "incidence",
    "centroid_operator",
    "vertex_order",
)


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class DenseMesh:
    """An immutable mesh of quads and triangles with its link to the coarse mesh.

    Attributes
    ----------
    vertices : ndarray, shape (n, 3)
        Vertex positions (read-only).
    faces : ndarray of int, shape (F, 4)
        Counter-clockwise corners; triangles as ``(a, b, c, c)``.
    coarse_vertices : ndarray of int, shape (n_coarse,)
        Dense vertex of each coarse vertex (empty when the mesh has no coarse origin).
    coarse_edges : ndarray of int, shape (m, 2)
        The coarse edges ``(u, v)``, ``u < v``.
    coarse_edge_paths : ndarray of int, shape (m, d + 1)
        Dense vertex path along each coarse edge, from ``u`` to ``v``.
    face_origin : ndarray of int, shape (F,)
        Coarse face each dense face comes from (-1 when unknown).
    density : int
        Number of dense segments per coarse edge (0 when the mesh has no coarse origin).

    Raises
    ------
    MeshError
        If an array has the wrong shape, a face index is out of range, a face has fewer than
        three distinct corners, or a vertex position is not finite.
    """

    vertices: np.ndarray
    faces: np.ndarray
    coarse_vertices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    coarse_edges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    coarse_edge_paths: np.ndarray = field(default_factory=lambda: np.zeros((0, 1), dtype=np.int64))
    face_origin: np.ndarray | None = None
    density: int = 0

    def __post_init__(self) -> None:
        xyz = np.array(self.vertices, dtype=float)
        if xyz.ndim != 2 or xyz.shape[1] not in (2, 3):
            raise MeshError(f"dense vertices must have shape (n, 3), got {xyz.shape}")
        if xyz.shape[1] == 2:
            xyz = np.column_stack([xyz, np.zeros(len(xyz))])
        bad = np.flatnonzero(~np.isfinite(xyz).all(axis=1))
        if bad.size:
            raise MeshError(f"dense vertex {bad[0]} has a non-finite position {xyz[bad[0]]}")
        faces = np.array(self.faces, dtype=np.int64)
        if faces.ndim != 2 or faces.shape[1] != 4:
            raise MeshError(f"dense faces must have shape (F, 4), got {faces.shape}")
        bad = np.flatnonzero(((faces < 0) | (faces >= len(xyz))).any(axis=1))
        if bad.size:
            raise MeshError(
                f"dense face {bad[0]} {faces[bad[0]].tolist()} has a vertex index "
                f"out of range ({len(xyz)} vertices)"
            )
        s = np.sort(faces, axis=1)
        distinct = 1 + (np.diff(s, axis=1) != 0).sum(axis=1)
        tri = faces[:, 2] == faces[:, 3]
        bad = np.flatnonzero((distinct < 3) | (tri & (distinct != 3)) | (~tri & (distinct != 4)))
        if bad.size:
            raise MeshError(
                f"dense face {bad[0]} {faces[bad[0]].tolist()} is neither a quad nor "
                "a triangle (a, b, c, c)"
            )
        origin = self.face_origin
        origin = np.full(len(faces), -1, dtype=np.int64) if origin is None else np.array(origin)
        if origin.shape != (len(faces),):
            raise MeshError(f"face_origin must have shape ({len(faces)},), got {origin.shape}")
        object.__setattr__(self, "vertices", _readonly(xyz))
        object.__setattr__(self, "faces", _readonly(faces))
        object.__setattr__(self, "face_origin", _readonly(origin.astype(np.int64)))
        for name in ("coarse_vertices", "coarse_edges", "coarse_edge_paths"):
            object.__setattr__(self, name, _readonly(np.array(getattr(self, name), dtype=np.int64)))

    @classmethod
    def from_polygons(
        cls, vertices: np.ndarray | Sequence, polygons: Sequence[Sequence[int]]
    ) -> DenseMesh:
        """Build a dense mesh from faces given as 3- or 4-sequences.

        Raises
        ------
        MeshError
            If a polygon has neither 3 nor 4 corners.
        """
        rows = []
        for i, p in enumerate(polygons):
            p = [int(v) for v in p]
            if len(p) == 3:
                p.append(p[2])
            elif len(p) != 4:
                raise MeshError(f"dense face {i} {tuple(p)} has {len(p)} corners, not 3 or 4")
            rows.append(p)
        return cls(vertices, np.array(rows, dtype=np.int64).reshape(-1, 4))

    # ------------------------------------------------------------------ sizes
    @property
    def n_vertices(self) -> int:
        return self.vertices.shape[0]

    @property
    def n_faces(self) -> int:
        return self.faces.shape[0]

    @property
    def n_edges(self) -> int:
        return self.edges.shape[0]

    @property
    def euler_characteristic(self) -> int:
        """V - E + F."""
        return self.n_vertices - self.n_edges + self.n_faces

    # ------------------------------------------------------------------ topology (cached)
    @cached_property
    def is_triangle(self) -> np.ndarray:
        """Boolean mask of the triangles."""
        return _readonly(self.faces[:, 2] == self.faces[:, 3])

    @cached_property
    def corner_count(self) -> np.ndarray:
        """Number of distinct corners of each face (3 or 4)."""
        return _readonly(np.where(self.is_triangle, 3, 4))

    @cached_property
    def _halfedges(self) -> tuple[np.ndarray, np.ndarray]:
        """Directed edges ``(u, v)`` (degenerate ``(c, c)`` dropped) and their faces."""
        u = self.faces.reshape(-1)
        v = np.roll(self.faces, -1, axis=1).reshape(-1)
        face = np.repeat(np.arange(self.n_faces), 4)
        keep = u != v
        return np.column_stack([u[keep], v[keep]]), face[keep]

    @cached_property
    def edges(self) -> np.ndarray:
        """Undirected edges ``(u, v)``, ``u < v``, sorted, shape (E, 2)."""
        he, _ = self._halfedges
        n = self.n_vertices
        key = np.sort(np.minimum(he[:, 0], he[:, 1]) * n + np.maximum(he[:, 0], he[:, 1]))
        # sort-based: numpy's hash-based unique is ten times slower on these small arrays
        key = key[np.concatenate([[True], key[1:] != key[:-1]])]
        return _readonly(np.column_stack([key // n, key % n]))

    @cached_property
    def edge_faces(self) -> np.ndarray:
        """Faces on the left and right of each edge ``(u, v)`` (-1 on the boundary), (E, 2)."""
        he, face = self._halfedges
        n = self.n_vertices
        lo, hi = np.minimum(he[:, 0], he[:, 1]), np.maximum(he[:, 0], he[:, 1])
        index = np.searchsorted(self.edges[:, 0] * n + self.edges[:, 1], lo * n + hi)
        side = (he[:, 0] > he[:, 1]).astype(np.int64)  # 0: the face runs u -> v
        slot = index * 2 + side
        bad = np.flatnonzero(np.bincount(slot, minlength=2 * self.n_edges) > 1)
        if bad.size:
            raise MeshError(
                f"dense edge {self.edges[bad[0] // 2].tolist()} is run in the same "
                "direction by two faces (inconsistent orientation or non-manifold)"
            )
        out = np.full((self.n_edges, 2), -1, dtype=np.int64)
        out[index, side] = face
        return _readonly(out)

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """Indices (into :attr:`edges`) of the edges with a single face."""
        return _readonly(np.flatnonzero((self.edge_faces < 0).any(axis=1)))

    @cached_property
    def boundary_loops(self) -> tuple[np.ndarray, ...]:
        """Boundary loops as vertex cycles in face orientation, each starting at its least
        vertex, sorted by that vertex."""
        e = self.edges[self.boundary_edges]
        ef = self.edge_faces[self.boundary_edges]
        # the face is on the left of u -> v when it is stored in column 0
        start = np.where(ef[:, 0] >= 0, e[:, 0], e[:, 1])
        end = np.where(ef[:, 0] >= 0, e[:, 1], e[:, 0])
        nxt = dict(zip(start.tolist(), end.tolist(), strict=True))
        return tuple(_readonly(np.array(loop, dtype=np.int64)) for loop in successor_loops(nxt))

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        """Sorted indices of the boundary vertices."""
        return _readonly(np.unique(self.edges[self.boundary_edges]))

    @cached_property
    def boundary_mask(self) -> np.ndarray:
        """Boolean mask of the boundary vertices."""
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[self.boundary_vertices] = True
        return _readonly(mask)

    @cached_property
    def incidence(self) -> sp.csr_matrix:
        """Vertex-face incidence, an (n, F) 0/1 CSR matrix (a triangle's corner counted once)."""
        rows, cols = self._corner_pairs
        data = np.ones(rows.size)
        return sp.csr_matrix((data, (rows, cols)), shape=(self.n_vertices, self.n_faces))

    @cached_property
    def centroid_operator(self) -> sp.csr_matrix:
        """The (F, n) CSR matrix mapping vertex positions to face vertex centroids."""
        rows, cols = self._corner_pairs
        data = 1.0 / self.corner_count[cols]
        return sp.csr_matrix((data, (cols, rows)), shape=(self.n_faces, self.n_vertices))

    @cached_property
    def vertex_order(self) -> np.ndarray:
        """Reverse Cuthill–McKee order of the vertices, face diagonals counted as edges: the
        elimination order that keeps the band of the meshes' Laplacian-like matrices narrow."""
        quads = self.faces[~self.is_triangle]
        pairs = np.vstack([self.edges, quads[:, [0, 2]], quads[:, [1, 3]]])
        return _readonly(rcm_order(self.n_vertices, pairs[:, 0], pairs[:, 1]))

    @cached_property
    def _corner_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """(vertex, face) of every distinct corner."""
        keep = np.ones((self.n_faces, 4), dtype=bool)
        keep[:, 3] = ~self.is_triangle
        face = np.broadcast_to(np.arange(self.n_faces)[:, None], (self.n_faces, 4))
        return self.faces[keep], face[keep]

    # ------------------------------------------------------------------ values
    def polygons(self) -> list[tuple[int, ...]]:
        """Faces as tuples of their distinct corners (3 or 4)."""
        return [
            tuple(f[:3]) if t else tuple(f)
            for f, t in zip(self.faces.tolist(), self.is_triangle.tolist(), strict=True)
        ]

    def with_vertices(self, vertices: np.ndarray) -> DenseMesh:
        """Return the same mesh with other vertex positions (topology caches carried over).

        Raises
        ------
        MeshError
            If ``vertices`` has not the shape (n, 3) or holds a non-finite value.
        """
        xyz = np.array(vertices, dtype=float)
        if xyz.shape != self.vertices.shape:
            raise MeshError(f"vertices must have shape {self.vertices.shape}, got {xyz.shape}")
        bad = np.flatnonzero(~np.isfinite(xyz).all(axis=1))
        if bad.size:
            raise MeshError(f"dense vertex {bad[0]} has a non-finite position {xyz[bad[0]]}")
        new = object.__new__(DenseMesh)
        for name in (
            "faces",
            "coarse_vertices",
            "coarse_edges",
            "coarse_edge_paths",
            "face_origin",
            "density",
        ):
            object.__setattr__(new, name, getattr(self, name))
        object.__setattr__(new, "vertices", _readonly(xyz))
        for name in (*_TOPOLOGY_CACHES, "_halfedges", "_corner_pairs"):
            if name in self.__dict__:
                new.__dict__[name] = self.__dict__[name]
        return new

    def __setstate__(self, state: dict) -> None:
        # unpickled arrays come back writeable: keep the value immutable
        self.__dict__.update(state)
        for value in state.values():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    def __repr__(self) -> str:
        return (
            f"DenseMesh({self.n_vertices} vertices, {self.n_faces} faces, "
            f"{int(self.is_triangle.sum())} triangles, density {self.density})"
        )
