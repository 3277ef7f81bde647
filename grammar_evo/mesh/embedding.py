"""Clean plan positions for a coarse mesh: boundary on a curve, interior by Tutte's embedding.

Strip additions place new vertices roughly (a third of the way into faces), and repeated rules
drift. A design problem redraws its meshes with :func:`embed_on_curve`: the outer boundary loop
is spread along a closed curve, optionally with some vertices anchored at given curve
parameters (the corners of a square), and every interior vertex is put at the mean of its
neighbours (Tutte's barycentric embedding: planar, without fold-overs, for a convex boundary).
Inner boundary loops (holes) are left to the barycentric solve as well.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from grammar_evo.mesh.quadmesh import QuadMesh

Curve = Callable[[np.ndarray], np.ndarray]
"""A closed plan curve: parameters t (n,) in [0, 1) to points (n, 2), t = 0 and 1 alike."""


def parametric_ellipse(a: float, b: float) -> Curve:
    """Return the ellipse of semi-axes ``a`` (x) and ``b`` (y) about the origin as a
    :data:`Curve`: counter-clockwise, t in [0, 1) a fraction of the polar angle (not of the arc
    length, unlike :class:`grammar_evo.geometry.curves.Ellipse`).

    Examples
    --------
    >>> parametric_ellipse(2.0, 1.0)(np.array([0.0, 0.25])).round(12).tolist()
    [[2.0, 0.0], [0.0, 1.0]]
    """

    def point(t: np.ndarray) -> np.ndarray:
        angle = 2 * np.pi * np.asarray(t)
        return np.column_stack([a * np.cos(angle), b * np.sin(angle)])

    return point


def parametric_square(side: float, center: tuple[float, float] = (0.0, 0.0)) -> Curve:
    """Return the square of side ``side`` centred on ``center`` as a :data:`Curve`:
    counter-clockwise from its lower-left corner, t = 0, 0.25, 0.5, 0.75 at the corners (unlike
    :func:`grammar_evo.geometry.curves.square`, an arc-length curve with a corner at its origin).

    Examples
    --------
    >>> parametric_square(2.0)(np.array([0.0, 0.125, 0.5])).tolist()
    [[-1.0, -1.0], [0.0, -1.0], [1.0, 1.0]]
    """
    cx, cy = center
    h = side / 2
    corners = np.array([(-h, -h), (h, -h), (h, h), (-h, h), (-h, -h)]) + (cx, cy)

    def point(t: np.ndarray) -> np.ndarray:
        t = np.mod(np.asarray(t, dtype=float), 1.0) * 4
        k = np.minimum(t.astype(int), 3)
        f = (t - k)[:, None]
        return corners[k] * (1 - f) + corners[k + 1] * f

    return point


def largest_loop(vertices: np.ndarray, loops: Sequence[Sequence[int]]) -> tuple[int, float]:
    """Return the index of the loop of vertex indices enclosing the largest plan area (the first
    of equals) and its signed area, positive when the loop runs counter-clockwise: how the outer
    boundary of a coarse or a dense mesh is found.

    Raises
    ------
    ValueError
        If there is no loop.
    """
    if not loops:
        raise ValueError("there is no loop to choose the largest of")
    areas = []
    for loop in loops:
        p = vertices[list(loop), :2]
        areas.append(
            0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
        )
    best = max(range(len(loops)), key=lambda i: abs(areas[i]))
    return best, areas[best]


def outer_boundary(mesh: QuadMesh) -> tuple[int, ...]:
    """The boundary loop of largest plan area (counter-clockwise when the faces are).

    Raises
    ------
    ValueError
        If the mesh has no boundary.
    """
    return mesh.boundaries[largest_loop(mesh.vertices, mesh.boundaries)[0]]


def boundary_parameters(
    mesh: QuadMesh, loop: tuple[int, ...], anchors: Mapping[int, float] | None = None
) -> np.ndarray:
    """Curve parameters of the loop's vertices: evenly spaced between anchors, or (without
    anchors) evenly spaced with the offset that best matches the vertices' current angles."""
    n = len(loop)
    if not anchors:
        xy = mesh.vertices[list(loop), :2] - mesh.vertices[list(loop), :2].mean(axis=0)
        theta = np.arctan2(xy[:, 1], xy[:, 0]) / (2 * np.pi)
        base = np.arange(n) / n
        # circular mean of the offsets between current angles and the even spacing
        shift = np.angle(np.exp(2j * np.pi * (theta - base)).mean()) / (2 * np.pi)
        return np.mod(base + shift, 1.0)
    pos = {v: i for i, v in enumerate(loop)}
    fixed = sorted((pos[v], t % 1.0) for v, t in anchors.items())
    params = np.empty(n)
    for k, (i, ti) in enumerate(fixed):
        j, tj = fixed[(k + 1) % len(fixed)]
        steps = (j - i) % n or n
        span = (tj - ti) % 1.0 or 1.0
        for s in range(steps):
            params[(i + s) % n] = (ti + span * s / steps) % 1.0
    return params


def embed_on_curve(
    mesh: QuadMesh, curve: Curve, anchors: Mapping[int, float] | None = None
) -> QuadMesh:
    """Return ``mesh`` with its outer boundary on ``curve`` and interior vertices at the mean
    of their neighbours (z = 0)."""
    loop = outer_boundary(mesh)
    n = mesh.n_vertices
    fixed = np.zeros(n, dtype=bool)
    fixed[list(loop)] = True
    xy = np.zeros((n, 2))
    xy[list(loop)] = curve(boundary_parameters(mesh, loop, anchors))
    e = np.asarray(mesh.edges)
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    adj = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    lap = sp.diags(np.asarray(adj.sum(axis=1)).ravel()) - adj
    free = ~fixed
    if free.any():
        a = lap[free][:, free].tocsc()
        rhs = -lap[free][:, fixed] @ xy[fixed]
        solve = spla.factorized(a)
        xy[free] = np.column_stack([solve(rhs[:, 0]), solve(rhs[:, 1])])
    return mesh.with_vertices(np.column_stack([xy, np.zeros(n)]))
