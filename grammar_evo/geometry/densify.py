"""Densification: every strip of a coarse mesh subdivided with the same density ``d``.

Every coarse edge is cut into ``d`` segments, so every strip gets ``d`` dense strips. A coarse
quad becomes a ``d × d`` grid of quads. A pseudo-quad ``(a, b, p, p)`` becomes the same grid
with its ``(p, p)`` side collapsed onto the pole: its ``d - 1`` rows next to ``(a, b)`` are
``d (d - 1)`` quads and its last row, at the pole, is a fan of ``d`` triangles ``(x, y, p)``.
Either way a coarse face gives ``d²`` dense faces, so a mesh of ``F`` faces has ``F d²`` dense
faces, ``d · #pseudo-quads`` of them triangles.

Dense vertices are numbered: the coarse vertices first (coarse vertex ``i`` is dense vertex
``i``), then the ``d - 1`` inner vertices of each coarse edge in the order of
:attr:`QuadMesh.edges`, then the ``(d - 1)²`` inner vertices of each coarse face. Dense faces
are numbered coarse face by coarse face. Initial positions are bilinear in each coarse face.
"""

from __future__ import annotations

import math

import numpy as np

from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.mesh.quadmesh import QuadMesh


def strip_density(mesh: QuadMesh, target_faces: int) -> int:
    """Return the density ``d = max(1, round(sqrt(target_faces / F)))`` (halves round up).

    Raises
    ------
    ValueError
        If ``target_faces`` is not a positive integer.
    """
    if int(target_faces) != target_faces or target_faces < 1:
        raise ValueError(f"target_faces must be a positive integer, got {target_faces!r}")
    return max(1, math.floor(math.sqrt(target_faces / mesh.n_faces) + 0.5))


def densify(mesh: QuadMesh, density: int) -> DenseMesh:
    """Return the dense mesh of ``mesh`` with ``density`` segments per coarse edge.

    The dense mesh is manifold, with the boundaries and Euler characteristic of ``mesh``.

    Raises
    ------
    ValueError
        If ``density`` is not a positive integer.
    """
    if int(density) != density or density < 1:
        raise ValueError(f"density must be a positive integer, got {density!r}")
    d = int(density)
    nc = mesh.n_vertices
    faces = np.array(mesh.faces, dtype=np.int64)
    n_faces = faces.shape[0]
    edges = np.array(mesh.edges, dtype=np.int64).reshape(-1, 2)
    m = edges.shape[0]
    xyz = mesh.vertices

    # paths along the coarse edges, u -> v
    paths = np.empty((m, d + 1), dtype=np.int64)
    paths[:, 0], paths[:, d] = edges[:, 0], edges[:, 1]
    paths[:, 1:d] = nc + np.arange(m * (d - 1)).reshape(m, d - 1)
    t = np.arange(1, d) / d
    edge_xyz = (
        xyz[edges[:, 0], None] + t[None, :, None] * (xyz[edges[:, 1]] - xyz[edges[:, 0]])[:, None]
    )

    # the path along each side (x -> y) of each face; a pole side (p, p) stays at p
    x, y = faces, np.roll(faces, -1, axis=1)
    lo, hi = np.minimum(x, y), np.maximum(x, y)
    k = np.searchsorted(edges[:, 0] * nc + edges[:, 1], lo * nc + hi)
    k = np.minimum(k, max(m - 1, 0))
    sides = np.where((x < y)[..., None], paths[k], paths[k][..., ::-1])
    pole_side = x == y
    sides[pole_side] = x[pole_side][:, None]

    grid = np.empty((n_faces, d + 1, d + 1), dtype=np.int64)
    first_inner = nc + m * (d - 1)
    grid[:, 1:d, 1:d] = first_inner + np.arange(n_faces * (d - 1) ** 2).reshape(
        n_faces, d - 1, d - 1
    )
    grid[:, :, 0] = sides[:, 0]
    grid[:, d, :] = sides[:, 1]
    grid[:, :, d] = sides[:, 2, ::-1]
    grid[:, 0, :] = sides[:, 3, ::-1]

    s = np.arange(1, d) / d
    si, tj = s[:, None, None], s[None, :, None]
    c = xyz[faces]  # (F, 4, 3)
    inner_xyz = (
        (1 - si) * (1 - tj) * c[:, None, None, 0]
        + si * (1 - tj) * c[:, None, None, 1]
        + si * tj * c[:, None, None, 2]
        + (1 - si) * tj * c[:, None, None, 3]
    )

    vertices = np.concatenate([xyz, edge_xyz.reshape(-1, 3), inner_xyz.reshape(-1, 3)])
    dense_faces = np.stack(
        [grid[:, :-1, :-1], grid[:, 1:, :-1], grid[:, 1:, 1:], grid[:, :-1, 1:]], axis=-1
    ).reshape(-1, 4)
    return DenseMesh(
        vertices=vertices,
        faces=dense_faces,
        coarse_vertices=np.arange(nc),
        coarse_edges=edges,
        coarse_edge_paths=paths,
        face_origin=np.repeat(np.arange(n_faces), d * d),
        density=d,
    )


def densify_to(mesh: QuadMesh, target_faces: int = 500) -> DenseMesh:
    """Return ``densify(mesh, strip_density(mesh, target_faces))``."""
    return densify(mesh, strip_density(mesh, target_faces))
