"""Builders of simple coarse meshes: grids, pole discs and annuli (for tests, demos, problems)."""

from __future__ import annotations

import numpy as np

from grammar_evo.mesh.quadmesh import QuadMesh


def grid(nx: int, ny: int, size: tuple[float, float] = (1.0, 1.0)) -> QuadMesh:
    """Return an ``nx`` × ``ny`` grid of quads over ``[0, size[0]] × [0, size[1]]``.

    Vertex ``i * (ny + 1) + j`` sits at column ``i``, row ``j``.

    Examples
    --------
    >>> mesh = ge.grid(3, 2)
    >>> mesh.n_faces, mesh.n_vertices, mesh.n_strips
    (6, 12, 5)
    """
    if nx < 1 or ny < 1:
        raise ValueError(f"a grid needs at least one face in each direction, got {nx}×{ny}")
    xs = np.linspace(0.0, size[0], nx + 1)
    ys = np.linspace(0.0, size[1], ny + 1)
    vertices = [(x, y, 0.0) for x in xs for y in ys]

    def v(i: int, j: int) -> int:
        return i * (ny + 1) + j

    faces = [
        (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)) for i in range(nx) for j in range(ny)
    ]
    return QuadMesh(vertices, faces)


def pole_disc(k: int, radius: float = 1.0) -> QuadMesh:
    """Return a disc of ``k`` pseudo-quads around a central pole (vertex 0).

    Examples
    --------
    >>> disc = ge.pole_disc(4)
    >>> disc.n_faces, sorted(disc.poles), disc.faces[0]
    (4, [0], (1, 2, 0, 0))
    """
    if k < 2:
        raise ValueError(f"a pole disc needs at least 2 pseudo-quads, got {k}")
    angles = 2 * np.pi * np.arange(k) / k
    vertices = [(0.0, 0.0, 0.0)] + [(radius * np.cos(a), radius * np.sin(a), 0.0) for a in angles]
    faces = [(1 + i, 1 + (i + 1) % k, 0, 0) for i in range(k)]
    return QuadMesh(vertices, faces)


def annulus(k: int, rings: int = 1, radii: tuple[float, float] = (1.0, 2.0)) -> QuadMesh:
    """Return a ring of ``k`` × ``rings`` quads around a hole.

    Vertex ``r * k + i`` is on circle ``r`` (0 inner) at angle ``2πi/k``.

    Examples
    --------
    >>> ring = ge.annulus(8)
    >>> ring.n_faces, len(ring.boundaries), ring.n_strips
    (8, 2, 9)
    """
    if k < 3 or rings < 1:
        raise ValueError(f"an annulus needs k >= 3 and rings >= 1, got k={k}, rings={rings}")
    angles = 2 * np.pi * np.arange(k) / k
    rs = np.linspace(radii[0], radii[1], rings + 1)
    vertices = [(r * np.cos(a), r * np.sin(a), 0.0) for r in rs for a in angles]
    faces = []
    for r in range(rings):
        for i in range(k):
            j = (i + 1) % k
            faces.append((r * k + i, (r + 1) * k + i, (r + 1) * k + j, r * k + j))
    return QuadMesh(vertices, faces)
