"""How a plan evaluator anchors a coarse mesh to its problem: the design key's extra colours.

A coarse mesh's isomorphism class (the paper's mesh equality) does not fix the structure a
plan evaluator analyses: the evaluator puts one coarse boundary vertex on each corner of its
boundary curve (the supports), chosen from the coarse vertex positions, and where the
relaxation then takes the rest (a unique fixed point), and so where the point load falls,
follows from the mesh together with that choice. Two meshes are the same structure when an
isomorphism maps the vertices on the corners of one onto those of the other, corner for
corner, up to a symmetry of the problem (a plan isometry mapping the boundary curve, its
corners, the surface and the load point onto themselves).

:class:`PlanAnchors` labels the coarse vertices by the corners they are put on, once per
symmetry of the problem (the corners permuted by it); the design key is the least canonical key
over those labellings (:func:`grammar_evo.mesh.isomorphism.anchored_key`).

A smooth boundary has no corners, and its relaxation holds no vertex: the pattern slides round
the curve to a fixed point, but which one depends on how the pattern starts — on an ellipse,
turned one way or the other against its axes (one 6-face gridshell design: LP 12 % apart).
There the anchors are the curve's *features*, the ends of an ellipse's long axis: each labels
the coarse boundary vertex closest to it, the start that decides the turn. This is a proxy, not
exact: on a grown ellipse space (analysis/benchmarks/bench_identity.py) no design key holds
structures apart by more than the solvers' tolerance, but a few keys (16 pairs of 92) are one
structure reached from starts labelled differently (evaluated twice, never merged wrongly).

The placement depends on the coarse positions in no other way with the evaluators' default
``pin="none"`` and a single boundary; with ``pin="corners"`` or ``"boundary"`` pinned vertices,
and the vertices of holes without curves of their own (which the relaxation leaves where they
are), keep their drawn positions, which no discrete key captures. A hole with its own curve
has a coarse vertex on each of its corners, chosen from the drawn positions like the outer
ones, but not labelled here (yet): keys may merge designs that hold a hole's corners on
different vertices.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.corners import assign_corners
from grammar_evo.geometry.curves import BoundaryCurve, Ellipse
from grammar_evo.mesh.embedding import largest_loop
from grammar_evo.mesh.quadmesh import QuadMesh

_CURVE_SAMPLES = 97
_SURFACE_SAMPLES = 9
_REL_TOL = 1e-7
"""Tolerance of the symmetry checks, relative to the curve length (heights to the surface's
own range): problem data given to a few digits still count as symmetric."""


def _candidates(points: np.ndarray, centre: np.ndarray) -> list[np.ndarray]:
    """Orthogonal 2×2 maps about ``centre`` that may map the corner ``points`` onto
    themselves: rotations taking the first corner to each corner, mirrors through each corner
    and each midpoint of two consecutive corners."""
    rel = points - centre
    angles = np.arctan2(rel[:, 1], rel[:, 0])
    mids = (rel + np.roll(rel, -1, axis=0)) / 2
    mid_angles = np.arctan2(mids[:, 1], mids[:, 0])
    out = []
    for a in angles - angles[0]:
        c, s = np.cos(a), np.sin(a)
        out.append(np.array([[c, -s], [s, c]]))
    for a in np.concatenate([angles, mid_angles]):
        c, s = np.cos(2 * a), np.sin(2 * a)
        out.append(np.array([[c, s], [s, -c]]))
    return out


def problem_symmetries(
    boundary: BoundaryCurve,
    load_point: Sequence[float] | None = None,
    surface=None,
    support_points: Sequence[Sequence[float]] = (),
    point_loads: Sequence[Sequence[float]] = (),
) -> tuple[tuple[int, ...], ...]:
    """Return the permutations of the curve's corners (its :func:`features`) by the
    problem's plan symmetries.

    A candidate isometry (see :func:`_candidates`) is a symmetry when it maps the corners onto
    the corners, sampled curve points onto the curve, the load point onto itself and the
    surface's heights (sampled over the corners' bounding box) onto the same heights, and the
    ``support_points`` (supports at the nodes nearest them) onto support points, and the
    ``point_loads`` ``(x, y, force)`` onto point loads of the same force. Entry
    ``perm[i]`` is the corner that corner ``i`` goes to; the identity is always first.
    """
    points = boundary.point(features(boundary))
    k = points.shape[0]
    identity = tuple(range(k))
    if k < 2:
        return (identity,)
    centre = points.mean(axis=0)
    tol = _REL_TOL * boundary.length
    samples = boundary.point(np.linspace(0.0, boundary.length, _CURVE_SAMPLES, endpoint=False))
    grid = None
    if surface is not None:
        lo, hi = points.min(axis=0), points.max(axis=0)
        t = np.linspace(0.05, 0.95, _SURFACE_SAMPLES)
        gx, gy = np.meshgrid(lo[0] + t * (hi[0] - lo[0]), lo[1] + t * (hi[1] - lo[1]))
        grid = np.column_stack([gx.ravel(), gy.ravel()])
        heights = surface.height(grid)
        h_tol = _REL_TOL * max(float(np.ptp(heights)), 1.0)
    found = {identity}
    ordered = [identity]
    for rot in _candidates(points, centre):
        mapped = (points - centre) @ rot.T + centre
        dist = np.linalg.norm(mapped[:, None, :] - points[None, :, :], axis=2)
        perm = tuple(int(j) for j in dist.argmin(axis=1))
        if dist.min(axis=1).max() > tol or len(set(perm)) != k or perm in found:
            continue
        on_curve = (samples - centre) @ rot.T + centre
        if np.abs(boundary.point(boundary.project(on_curve)) - on_curve).max() > tol:
            continue
        if load_point is not None:
            lp = np.asarray(load_point, dtype=float)
            if np.linalg.norm((lp - centre) @ rot.T + centre - lp) > tol:
                continue
        if len(support_points):
            sp = np.asarray(support_points, dtype=float).reshape(-1, 2)
            moved = (sp - centre) @ rot.T + centre
            if np.linalg.norm(moved[:, None] - sp[None], axis=2).min(axis=1).max() > tol:
                continue
        if len(point_loads):
            pl = np.asarray(point_loads, dtype=float).reshape(-1, 3)
            moved = (pl[:, :2] - centre) @ rot.T + centre
            gaps = np.linalg.norm(moved[:, None] - pl[None, :, :2], axis=2)
            same = np.isclose(pl[:, None, 2], pl[None, :, 2], rtol=_REL_TOL, atol=0.0)
            if np.where(same, gaps, np.inf).min(axis=1).max() > tol:
                continue
        if (
            grid is not None
            and np.abs(surface.height((grid - centre) @ rot.T + centre) - heights).max() > h_tol
        ):
            continue
        found.add(perm)
        ordered.append(perm)
    return tuple(ordered)


def features(boundary: BoundaryCurve) -> np.ndarray:
    """Arc-length parameters of the points anchors refer to, in increasing order: the corners,
    or (a smooth ellipse) the two ends of its long axis; empty for another smooth curve (the
    ends of all four half-axes, or those of a coarse relaxation, split more designs that the
    evaluator sees as one)."""
    if boundary.corners.size or not isinstance(boundary, Ellipse):
        return boundary.corners
    cx, cy = boundary.centre
    if boundary.a >= boundary.b:
        ends = np.array([(cx + boundary.a, cy), (cx - boundary.a, cy)])
    else:
        ends = np.array([(cx, cy + boundary.b), (cx, cy - boundary.b)])
    return np.sort(boundary.project(ends))


def corner_assignment(
    mesh: QuadMesh,
    boundary: BoundaryCurve,
    corner_vertices: Sequence[int] | None = None,
    points: np.ndarray | None = None,
) -> tuple[int, ...]:
    """Return the coarse vertex the evaluator puts on each curve corner: the given
    ``corner_vertices``, or those :func:`grammar_evo.geometry.corners.assign_corners` picks
    on the outer loop (as :func:`grammar_evo.geometry.boundary.place_boundary` does); empty
    when the loop has fewer vertices than the curve has corners. ``points`` are the plan
    points of the curve's :func:`features`, computed when not given."""
    if corner_vertices is not None:
        return tuple(int(v) for v in corner_vertices)
    best, area = largest_loop(mesh.vertices, mesh.boundaries)
    loop = np.asarray(mesh.boundaries[best], dtype=np.int64)
    if area < 0:
        loop = loop[::-1]
    if points is None:
        points = boundary.point(features(boundary))
    try:
        chosen = assign_corners(mesh.vertices[loop, :2], points)
    except GeometryError:
        # fewer boundary vertices than corners: a design the evaluator rejects, one class
        return ()
    return tuple(int(loop[j]) for j in chosen)


@dataclass(frozen=True)
class PlanAnchors:
    """The anchoring of coarse meshes to a plan problem: corners and their symmetries.

    Attributes
    ----------
    boundary : BoundaryCurve
    corner_vertices : tuple of int or None
        The corner vertices fixed by the configuration (None: the closest ones).
    symmetries : tuple of tuple of int
        Corner permutations of the problem's symmetries (:func:`problem_symmetries`).
    """

    boundary: BoundaryCurve
    corner_vertices: tuple[int, ...] | None
    symmetries: tuple[tuple[int, ...], ...]

    @classmethod
    def of(cls, config) -> PlanAnchors | None:
        """The anchoring of an evaluator configured by ``config`` (its ``boundary``,
        ``relax.corner_vertices``, ``load_point``, ``surface``, ``support_points`` and
        ``point_loads`` where it has them), or
        None when its boundary has no :func:`features` (nothing to anchor to)."""
        boundary = getattr(config, "boundary", None)
        if not isinstance(boundary, BoundaryCurve) or features(boundary).size == 0:
            return None
        relax = getattr(config, "relax", None)
        fixed = getattr(relax, "corner_vertices", None)
        symmetries = problem_symmetries(
            boundary,
            getattr(config, "load_point", None),
            getattr(config, "surface", None),
            getattr(config, "support_points", ()) or (),
            getattr(config, "point_loads", ()) or (),
        )
        return cls(boundary, None if fixed is None else tuple(fixed), symmetries)

    def labellings(self, mesh: QuadMesh) -> np.ndarray:
        """Return the equivalent vertex labellings of ``mesh`` (one row per symmetry).

        A vertex's label is the bit set of the corners (permuted by the row's symmetry) it
        is put on, 0 for none. With more than five corners the label is one plus the corner's
        index instead (labels stay within the key's 62).
        """
        assigned = corner_assignment(
            mesh, self.boundary, self.corner_vertices, self._feature_points
        )
        bitmask = len(assigned) <= 5
        distinct = set()
        for perm in self.symmetries:
            labels: dict[int, int] = {}
            for corner, v in enumerate(assigned):
                if bitmask:
                    labels[v] = labels.get(v, 0) | 1 << perm[corner]
                else:
                    labels[v] = 1 + perm[corner]
            distinct.add(tuple(sorted(labels.items())))
        rows = np.zeros((len(distinct), mesh.n_vertices), dtype=np.int64)
        for r, labels in enumerate(distinct):
            for v, label in labels:
                rows[r, v] = label
        # in increasing order, row by row, as numpy's unique rows
        return rows[sorted(range(len(rows)), key=rows.tolist().__getitem__)]

    @cached_property
    def _feature_points(self) -> np.ndarray:
        # the plan points of the features, the same for every mesh (projections are costly)
        return self.boundary.point(features(self.boundary))
