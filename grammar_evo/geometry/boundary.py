"""Placing the boundary loops of a dense mesh on boundary curves.

Every coarse vertex of the outer loop goes to its closest curve point, or to the curve corner
it is assigned to; the ``d - 1`` dense vertices between two consecutive coarse vertices are
spaced evenly in arc length between them (:func:`place_knots`, which
:mod:`grammar_evo.geometry.holes` uses for the inner loops too). Sliding vertices are then
kept between the pinned vertices on either side of them (:func:`slide_bounds`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.corners import assign_corners
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.mesh.embedding import largest_loop
from grammar_evo.mesh.quadmesh import QuadMesh

_CLAMP = 1e-9
"""Fraction of the curve length kept between a sliding vertex and a pinned one."""


def coarse_corners(mesh: QuadMesh) -> tuple[int, ...]:
    """Return the coarse boundary vertices that belong to a single face (the mesh's corners)."""
    return tuple(v for v in sorted(mesh.boundary_vertices) if len(mesh.vertex_faces(v)) == 1)


def outer_loop(mesh: DenseMesh) -> np.ndarray:
    """The boundary loop enclosing the largest plan area, oriented counter-clockwise."""
    if not mesh.boundary_loops:
        raise GeometryError("the dense mesh has no boundary to put on the curve")
    best, area = largest_loop(mesh.vertices, mesh.boundary_loops)
    loop = mesh.boundary_loops[best]
    return loop if area > 0 else loop[::-1].copy()


def _assign_corners(
    mesh: DenseMesh,
    curve: BoundaryCurve,
    loop: np.ndarray,
    coarse: np.ndarray,
    corner_vertices: Sequence[int] | None,
) -> np.ndarray:
    """Positions in ``coarse`` (indices into ``loop``) of the vertices put on the corners."""
    corners = curve.corners
    if corners.size == 0:
        return np.zeros(0, dtype=np.int64)
    dense_ids = loop[coarse]
    if corner_vertices is not None:
        if len(corner_vertices) != corners.size:
            raise GeometryError(
                f"{len(corner_vertices)} corner vertices given for a curve with "
                f"{corners.size} corners"
            )
        where = {int(v): i for i, v in enumerate(dense_ids)}
        chosen = []
        for v in corner_vertices:
            dv = int(mesh.coarse_vertices[v]) if 0 <= v < mesh.coarse_vertices.size else -1
            if dv not in where:
                raise GeometryError(
                    f"corner vertex {v} is not a coarse vertex of the outer boundary"
                )
            chosen.append(where[dv])
        return np.array(chosen, dtype=np.int64)
    # the closest coarse vertices, or distinct ones in order where two corners share one
    return assign_corners(mesh.vertices[dense_ids, :2], curve.point(corners))


def place_boundary(
    mesh: DenseMesh, curve: BoundaryCurve, corner_vertices: Sequence[int] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Place the outer boundary loop on ``curve``.

    Returns
    -------
    loop : ndarray of int
        The outer loop, counter-clockwise, starting at a coarse vertex (a corner if any).
    params : ndarray
        Unwrapped increasing arc-length parameters of the loop vertices.
    corner_ids : ndarray of int
        Dense vertices put on the curve corners.

    Raises
    ------
    GeometryError
        If the loop has no coarse vertex, the coarse vertices are not in order along the
        curve, two of them land on the same point, or the corners cannot be assigned.
    """
    loop = outer_loop(mesh)
    coarse = np.flatnonzero(np.isin(loop, mesh.coarse_vertices))
    if coarse.size == 0:
        raise GeometryError("the outer boundary has no coarse vertex to place on the curve")
    corner_pos = _assign_corners(mesh, curve, loop, coarse, corner_vertices)
    return place_knots(mesh, loop, coarse, corner_pos, curve)


def place_knots(
    mesh: DenseMesh,
    loop: np.ndarray,
    knots: np.ndarray,
    corner_pos: np.ndarray,
    curve: BoundaryCurve,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Place a counter-clockwise ``loop`` on ``curve``: the vertices at the increasing loop
    positions ``knots`` at their closest curve points, those at ``knots[corner_pos]`` on the
    curve's corners (in corner order; empty: none held there), the others evenly spaced in
    arc length between.

    Returns ``(loop, params, corner_ids)`` as :func:`place_boundary` does, the loop rolled
    to start at the first corner vertex (or the first knot).

    Raises
    ------
    GeometryError
        If two knots land on the same curve point or they are not in order along the curve.
    """
    s = curve.project(mesh.vertices[loop[knots], :2])
    if corner_pos.size:
        s[corner_pos] = curve.corners
    corner_ids = loop[knots[corner_pos]]
    # start the loop at the first corner vertex (or any knot)
    first = int(corner_pos[0]) if corner_pos.size else 0
    shift = int(knots[first])
    loop = np.roll(loop, -shift)
    knots = np.mod(np.roll(knots, -first) - shift, loop.size)
    s = np.roll(s, -first)
    length = curve.length
    gaps = np.mod(np.diff(np.append(s, s[0])), length)
    if knots.size == 1:
        gaps = np.array([length])
    if np.any(gaps <= 1e-9 * length):
        i = int(np.flatnonzero(gaps <= 1e-9 * length)[0])
        a, b = loop[knots[i]], loop[knots[(i + 1) % knots.size]]
        raise GeometryError(
            f"coarse boundary vertices {a} and {b} land on the same point of the boundary curve"
        )
    winding = gaps.sum() / length
    if abs(winding - 1.0) > 1e-6:
        raise GeometryError(
            f"the coarse boundary vertices wind {winding:.0f} times around the "
            "boundary curve: they are not in order along it"
        )
    params = np.interp(
        np.arange(loop.size),
        np.append(knots, loop.size),
        np.concatenate([[s[0]], s[0] + np.cumsum(gaps)]),
    )
    return loop, params, corner_ids


def slide_bounds(
    params: np.ndarray, anchors: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray]:
    """Arc-length bounds of each loop vertex between the anchors before and after it."""
    n = params.size
    if not anchors.any():
        return np.full(n, -np.inf), np.full(n, np.inf)
    index = np.arange(n)
    last = np.maximum.accumulate(np.where(anchors, index, -1))
    # a vertex before the first anchor follows the last anchor, one turn earlier
    first_anchor, last_anchor = np.flatnonzero(anchors)[[0, -1]]
    lo = np.where(last >= 0, params[np.maximum(last, 0)], params[last_anchor] - length)
    nxt = np.minimum.accumulate(np.where(anchors, index, n)[::-1])[::-1]
    hi = np.where(nxt < n, params[np.minimum(nxt, n - 1)], params[first_anchor] + length)
    margin = _CLAMP * length
    return lo + margin, hi - margin
