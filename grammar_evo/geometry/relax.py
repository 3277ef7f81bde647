"""Relaxation: area-weighted Laplacian smoothing with the boundary sliding on a curve, in
plan or on a surface patch.

The outer boundary loop is placed on the curve (:func:`~grammar_evo.geometry.boundary.
place_boundary`), then the mesh is smoothed to the fixed point of area-weighted Laplacian
smoothing: every free vertex at the area-weighted mean ``Σ A_f c_f / Σ A_f`` of the centroids
``c_f`` of its faces, every sliding boundary vertex where the tangential part of the move to
that mean vanishes, never past the pinned vertices on either side of it. Each inner boundary
loop (a hole) given a curve of its own slides on it the same way, a vertex held on each of its
corners (:mod:`grammar_evo.geometry.holes`); without one it stays where it is.

Plain Jacobi smoothing needs over a thousand sweeps at 500 faces to settle within a millimetre
(its slow modes are global), so :func:`relax` iterates a better map to the same fixed point:
one exact solve of the frozen-area equations over the interior and the sliding boundary
together (:mod:`grammar_evo.geometry.smoothing`; solving them in turn leaves the pattern
sliding round the curve a slow mode), damped (undamped, area weighting makes the step
overshoot and oscillate) and accelerated by Anderson mixing of the last few iterates. The
factors are refreshed with the current areas on a schedule only, and in the first iterations
only while the areas still change (:data:`_REFRESH_CHANGE`): a stale factor makes a
quasi-Newton step with the same fixed point.

Given a surface (a height field over the plan, like the pillow's Bézier patch), the mesh is
relaxed on it (Oval et al., section 3.2.2: surface mapping and relaxation): the weights are
the 3D face areas of the mapped mesh and a vertex is at rest where the move to the 3D
area-weighted mean of its face centroids is normal to the surface (see
:mod:`grammar_evo.geometry.smoothing`). The unknowns are the plan positions, so every
iterate lies on the surface: lifting a plan point is its (exact) projection onto the patch.

A mesh with holes can have no fold-free smoothing fixed point: a coarse vertex of two faces
held on a convex corner of a courtyard (a 270° corner of the roof) is one such case, which no
weighting of the smoothing cures (see :mod:`grammar_evo.geometry.holes`). Where the fixed point
of a mesh with hole curves folds a face, it is the start of an untangling instead
(:mod:`grammar_evo.geometry.untangle`): the minimiser of a barrier energy of the face corners
reached from it, the free vertices moving in plan and the sliding ones along their curves
between the held ones, so that every loop stays on its own curve and its corners stay held.
The result has every quad convex; it is determined by the design (it starts from the fixed
point, which does not depend on the start; two drawings of a courtyard design end within
3e-9 m of each other). A mesh whose fixed point folds nothing, and every mesh with one
boundary, keeps the fixed point: the paper's relaxation, bit for bit as before. Surface
relaxations are untangled in plan and lifted onto the surface.

Some starts are ones the smoothing does not come back from (faces collapse on the way: the
equations turn singular, or the budget runs out) while other drawings of the same design
converge: where the start fails, the relaxation starts again from the Tutte embedding of the
placed boundaries (:func:`tutte_interior`, uniform weights), a start of the design alone.

The fixed point does not depend on the start. With the loop held at corners or pinned
vertices, the default tolerance (1e-9 × the curve length, 40 nm on the ellipse) puts the
results of two starts within a few 1e-9 × the curve length of each other; a loop that nothing
holds (the gridshell's) has a soft mode, the pattern sliding round the curve as a whole: there
the two stay within about 1e-8 × the curve length (measured on the test designs; solving the
interior and the boundary in turn left 1e-7), which moves the metrics by less than 1e-8.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from grammar_evo.errors import GeometryError
from grammar_evo.geometry import _relax_kernels as relax_kernels
from grammar_evo.geometry import _shape_kernels as kernels
from grammar_evo.geometry.anderson import AndersonMixer
from grammar_evo.geometry.areas import signed_plan_areas
from grammar_evo.geometry.boundary import place_boundary, slide_bounds
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.holes import LoopPlacement, match_holes, place_hole
from grammar_evo.geometry.smoothing import SmoothingSystem
from grammar_evo.geometry.surface import BezierPatch
from grammar_evo.geometry.untangle import Untangled, Untangler, corners_of, untangle
from grammar_evo.linalg.ordering import adjacency

_REFRESH = frozenset({1, 2, 3, 5, 8, 13, 21, 34, 55, 89})
"""Iterations that may refactorise the equations with the current weights."""

_REFRESH_CHANGE = 0.1
"""Largest relative change of a face area since the last factorisation at which an iteration
of :data:`_REFRESH` up to :data:`_SETTLING` keeps the factors (past it, it refactorises): the
areas have settled.

Chosen over the benchmark designs and members of the scalable families (20 relaxations, in
plan and on the pillow) and two slow ``scale_gridshell`` designs (83 and 74 iterations on the
full schedule): refactorising at every iteration of the schedule made 120 factorisations in
336 iterations; skipping past a 0.05, 0.1 or 0.25 change, 88, 80 and 73 in 336, 332 and 335,
the slow designs taking 85 and 69 iterations (0.25 slowed a folding mesh with a hole, below,
from 74 to 111). Off the schedule, refreshing at any iteration the areas moved by more than a
fraction, some folding meshes with holes (``tests/test_holes_untangle.py``) refactorised at
nearly every step and never settled."""

_SETTLING = 20
"""Iterations within which a scheduled refactorisation may be skipped (see
:data:`_REFRESH_CHANGE`); a slow design keeps every later one: skipping those too sent one of
the slow designs from 74 to 100 iterations, its budget, and another from 83 to 91."""


@dataclass(frozen=True)
class RelaxConfig:
    """Parameters of :func:`relax`.

    Attributes
    ----------
    iterations : int
        Budget of iterations (each one joint solve of interior and boundary); a design that
        needs more is reported as not converged (the paper problems' designs need 12 to 21).
    tolerance : float
        Converged when the undamped step moves no vertex more than ``tolerance`` × the curve
        length (1e-9: 40 nm on the 15 m × 10 m ellipse and on the 10 m square). A loose
        tolerance (1e-4, 4 mm) stops after a few iterations at a point that depends on the
        start: one design's metrics then differ by up to 0.3 % between the genomes giving it.
    damping : float
        Fraction of the step taken, in (0, 1].
    history : int
        Number of past iterates mixed by Anderson acceleration (0: none).
    corner_vertices : tuple of int or None
        Coarse vertices to put on the curve corners, in the curve's corner order; None picks
        the coarse boundary vertex closest to each corner.
    """

    iterations: int = 100
    tolerance: float = 1e-9
    damping: float = 0.6
    history: int = 5
    corner_vertices: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if self.iterations < 0 or int(self.iterations) != self.iterations:
            raise ValueError(f"iterations must be a non-negative integer, got {self.iterations}")
        if self.tolerance < 0:
            raise ValueError(f"tolerance must be non-negative, got {self.tolerance}")
        if not 0 < self.damping <= 1:
            raise ValueError(f"damping must be in (0, 1], got {self.damping}")
        if self.history < 0 or int(self.history) != self.history:
            raise ValueError(f"history must be a non-negative integer, got {self.history}")


@dataclass(frozen=True, eq=False)
class RelaxResult:
    """Outcome of :func:`relax`.

    Attributes
    ----------
    mesh : DenseMesh
        The relaxed mesh, in plan (z = 0), or on the surface it was relaxed on.
    iterations : int
        Iterations run.
    converged : bool
        Whether the tolerance was met within the budget (and, where the untangling ran, it
        settled with every corner turning the right way).
    residual : float
        Largest vertex move of the last undamped step, in length units.
    loop : ndarray of int
        The outer boundary loop placed on the curve, counter-clockwise in plan.
    params : ndarray
        Arc-length parameters of the ``loop`` vertices, unwrapped.
    corners : ndarray of int
        Dense vertices put on the curve corners, in the curve's corner order.
    pinned : ndarray of int
        Dense vertices of the outer loop that did not move along the curve (corners and
        ``pinned``).
    inverted : ndarray of int
        Faces whose plan orientation is reversed, or that collapsed (see
        :func:`orientation_defects`).
    concave : ndarray of int
        Faces, not inverted, with a reflex corner.
    holes : tuple of LoopPlacement
        The inner boundaries placed on their hole curves (empty when they stayed where they
        were).
    untangled : int
        Rounds of untangling run after the smoothing (0: the smoothing fixed point folded
        nothing, or the mesh has no hole curves; see the module docstring).
    """

    mesh: DenseMesh
    iterations: int
    converged: bool
    residual: float
    loop: np.ndarray
    params: np.ndarray
    corners: np.ndarray
    pinned: np.ndarray
    inverted: np.ndarray
    concave: np.ndarray
    holes: tuple[LoopPlacement, ...] = ()
    untangled: int = 0


def orientation_defects(
    xy: np.ndarray, mesh: DenseMesh, tol: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(inverted, concave)`` face indices of a counter-clockwise plan mesh.

    A face is inverted when its signed area is at most ``tol`` × the mean face area or one of
    its edges is at most ``tol`` × the mean edge length (it collapsed); concave when it is not
    inverted but a corner turns clockwise by more than ``tol`` radians. A triangle is never
    concave.
    """
    inverted, reflex = kernels.orientation_masks(
        np.ascontiguousarray(xy, dtype=float),
        np.ascontiguousarray(mesh.faces, dtype=np.int64),
        np.ascontiguousarray(mesh.is_triangle, dtype=np.bool_),
        float(tol),
    )
    return np.flatnonzero(inverted), np.flatnonzero(reflex & ~inverted)


def relax(
    mesh: DenseMesh,
    curve: BoundaryCurve,
    config: RelaxConfig = RelaxConfig(),
    pinned: Sequence[int] = (),
    surface: BezierPatch | None = None,
    holes: Sequence[BoundaryCurve] = (),
) -> RelaxResult:
    """Return the relaxation of ``mesh`` with its outer boundary sliding on ``curve``, and
    each inner boundary on its hole curve, in plan or, given ``surface``, on that surface.

    Parameters
    ----------
    mesh : DenseMesh
        A densified mesh (its coarse vertices must be known).
    curve : BoundaryCurve
    config : RelaxConfig
    pinned : sequence of int
        Dense boundary vertices that stay where they are placed on their curve (in addition
        to the corner vertices).
    surface : BezierPatch, optional
        Relax on this height field (3D areas; the result lies on it) instead of in plan.
    holes : sequence of BoundaryCurve
        One curve per inner boundary (paired by :func:`~grammar_evo.geometry.holes.
        match_holes`), on which it slides with a vertex held on each corner
        (:func:`~grammar_evo.geometry.holes.place_hole`); empty: the inner boundaries stay
        where they are.

    Raises
    ------
    GeometryError
        From :func:`~grammar_evo.geometry.boundary.place_boundary` and
        :func:`~grammar_evo.geometry.holes.place_hole`, for a pinned vertex off the
        boundary, when the mesh has another number of inner boundaries than ``holes``, or
        when the smoothing equations are singular. Inverted faces and a spent budget are
        reported in the result, not raised.
    """
    loop, params, corner_ids = place_boundary(mesh, curve, config.corner_vertices)
    rings = [LoopPlacement(curve, loop, params, corner_ids)]
    if holes:
        rings += [place_hole(mesh, ring, hole) for ring, hole in match_holes(mesh, holes)]
    pinned = np.asarray(pinned, dtype=np.int64).reshape(-1)
    on_boundary = np.isin(pinned, mesh.boundary_vertices)
    if not on_boundary.all():
        raise GeometryError(f"pinned vertex {int(pinned[~on_boundary][0])} is not on the boundary")
    anchors = [np.isin(r.loop, np.concatenate([r.corners, pinned])) for r in rings]
    bounds = [
        slide_bounds(r.params, held, r.curve.length) for r, held in zip(rings, anchors, strict=True)
    ]
    lo = np.concatenate([b[0][~held] for b, held in zip(bounds, anchors, strict=True)])
    hi = np.concatenate([b[1][~held] for b, held in zip(bounds, anchors, strict=True)])
    curves = SlidingCurves([r.curve for r in rings], [int((~held).sum()) for held in anchors])
    system = SmoothingSystem(
        mesh, np.concatenate([r.loop[~held] for r, held in zip(rings, anchors, strict=True)])
    )
    xy = mesh.vertices[:, :2].copy()
    for r in rings:
        xy[r.loop] = r.curve.point(r.params)
    nf = system.free.size

    def unpack(z: np.ndarray) -> np.ndarray:
        out = xy.copy()
        out[system.free] = z[: 2 * nf].reshape(nf, 2)
        out[system.sliding] = curves.point(z[2 * nf :])
        return out

    at = xy.copy()  # the plan points of the current iterate, rewritten at each step
    points = np.zeros((len(xy), 3)) if surface is not None else at
    factors: list = []  # the areas last factorised, and their two factors

    def step(z: np.ndarray, iteration: int) -> tuple[np.ndarray, np.ndarray, float]:
        """One joint solve of the interior and the sliding boundary from the state ``z``, at
        ``iteration`` (counted from 1), with factors of the current areas on the schedule
        (unless they have settled), else the last ones: the next state, the damped step to
        it and the largest move (see ``_relax_kernels.advance``)."""
        s = z[2 * nf :]
        at[system.free] = z[: 2 * nf].reshape(nf, 2)
        at[system.sliding] = curves.point(s)
        slopes = None
        if surface is not None:
            # the energy is measured on the surface; a vertex the mixing pushes past the
            # boundary is measured at the patch's edge (height_and_slopes clamps: were it left
            # there, its faces would be found inverted)
            points[:, :2] = at
            points[:, 2], slopes = surface.height_and_slopes(at)
        area, gradient = system.areas_and_gradient(points, slopes)
        tangents = curves.tangent(s)
        # the areas settle after the first few steps: refactorising after that only costs
        # time (the fixed point does not depend on the factor used), except for a slow
        # design, which keeps the later ones; areas are positive
        refresh = not factors or iteration in _REFRESH
        if refresh and factors and iteration <= _SETTLING:
            refresh = np.abs(area / factors[0] - 1.0).max() > _REFRESH_CHANGE
        if refresh:
            w = system.pair_weights(area)
            interior = system.interior_factor(w)
            factors[:] = area, interior, system.coupled_factor(w, tangents, interior)
        move, shift = system.coupled_step(gradient, tangents, *factors[1:])
        return relax_kernels.advance(z, move, shift, lo, hi, config.damping)

    stop = config.tolerance * curve.length

    def settle(z: np.ndarray) -> tuple[np.ndarray, int, float]:
        """Iterate from ``z``: the last iterate, the iterations run and the last residual."""
        factors.clear()
        mixer = AndersonMixer(config.history)
        done, residual, best = 0, np.inf, np.inf
        while done < config.iterations:
            done += 1
            g, damped, residual = step(z, done)
            if residual <= stop:
                return g, done, residual
            if residual > 10.0 * best:
                # the mixing went astray: restart it from the plain damped step
                mixer.reset()
            best = min(best, residual)
            z = mixer.mix(z, damped)
            z[2 * nf :] = np.clip(z[2 * nf :], lo, hi)
        return z, done, residual

    placed_params = [r.params[~held] for r, held in zip(rings, anchors, strict=True)]
    z = np.concatenate([np.take(xy, system.free, 0).reshape(-1), *placed_params])
    try:
        z, done, residual = settle(z)
        failure = None
    except np.linalg.LinAlgError as err:
        failure, done, residual = err, 0, np.inf
    if not residual <= stop:
        # some decoded placements are starts the smoothing does not come back from (faces
        # collapse on the way: singular equations, or no convergence within the budget) while
        # other genomes of the same design converge to its fixed point; the uniform-weight
        # (Tutte) embedding of the placed boundaries depends on the design alone
        try:
            tutte = tutte_interior(mesh, system.free, xy).reshape(-1)
            again, more, residual_again = settle(np.concatenate([tutte, *placed_params]))
        except (np.linalg.LinAlgError, GeometryError) as err:
            if failure is not None:
                raise GeometryError(f"the smoothing equations are singular: {failure}") from err
        else:
            if residual_again <= stop or failure is not None:
                z, done, residual = again, done + more, residual_again
    xy = unpack(z)
    untangled = None
    if len(rings) > 1 and orientation_defects(xy, mesh)[0].size:
        # a mesh with holes whose smoothing fixed point folds: the fixed point of the
        # untangling energy reached from it instead (see the module docstring)
        untangled = _untangle(mesh, system, curves, xy, z, (lo, hi), stop)
        z, xy = untangled.z, unpack(untangled.z)
    placed = []
    for r, held, s in zip(rings, anchors, curves.split(z[2 * nf :]), strict=True):
        params = r.params.copy()
        params[~held] = s
        placed.append(LoopPlacement(r.curve, r.loop, params, r.corners))
    height = np.zeros(len(xy)) if surface is None else surface.height(surface.clamp(xy))
    relaxed = mesh.with_vertices(np.column_stack([xy, height]))
    inverted, concave = orientation_defects(xy, relaxed)
    return RelaxResult(
        mesh=relaxed,
        iterations=done,
        converged=residual <= stop and (untangled is None or untangled.converged),
        residual=residual,
        loop=loop,
        params=placed[0].params,
        corners=corner_ids,
        pinned=loop[anchors[0]],
        inverted=inverted,
        concave=concave,
        holes=tuple(placed[1:]),
        untangled=0 if untangled is None else untangled.rounds,
    )


def tutte_interior(mesh: DenseMesh, free: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Plan positions (len(free), 2) of the ``free`` vertices at the mean of their neighbours
    (uniform weights), every other vertex held at ``xy``: the Tutte embedding.

    Raises
    ------
    GeometryError
        If a connected part of the free vertices touches no held vertex.
    """
    graph = adjacency(mesh.n_vertices, mesh.edges)
    held = np.setdiff1d(np.arange(mesh.n_vertices), free)
    rows = graph[free]
    degree = np.asarray(rows.sum(axis=1)).ravel()
    lhs = (sp.diags(degree) - rows[:, free]).tocsc()
    rhs = rows[:, held] @ xy[held]
    solved = spla.spsolve(lhs, rhs)
    if not np.all(np.isfinite(solved)):
        raise GeometryError("the Tutte embedding is singular: free vertices hold to nothing")
    return solved.reshape(len(free), 2)


def _untangle(mesh, system, curves, xy, z, limits, stop) -> Untangled:
    """Untangle the plan ``xy`` of the unknowns ``z`` of :func:`relax`: the free vertices of
    ``system`` in plan, the sliding ones along their ``curves`` within ``limits``."""
    area = float(signed_plan_areas(xy, mesh.faces).sum())
    corners = corners_of(mesh.faces, mesh.is_triangle, mesh.boundary_mask)
    u = Untangler(xy, system.free, system.sliding, curves, corners, np.sqrt(area / mesh.n_faces))
    free = np.full(2 * system.free.size, np.inf)
    lo, hi = (np.concatenate([-free, limits[0]]), np.concatenate([free, limits[1]]))
    return untangle(u, z, lo, hi, stop)


class SlidingCurves:
    """The curves the sliding vertices lie on, one per boundary loop: consecutive slices of
    the vector of their arc-length parameters, in loop order."""

    def __init__(self, curves: Sequence[BoundaryCurve], sizes: Sequence[int]):
        self.curves = tuple(curves)
        self.cuts = np.cumsum(sizes)[:-1]

    def split(self, s: np.ndarray) -> list[np.ndarray]:
        """The parameters ``s`` of all sliding vertices, one array per loop."""
        return np.split(s, self.cuts)

    def _each(self, s: np.ndarray, method: str) -> np.ndarray:
        if len(self.curves) == 1:
            return getattr(self.curves[0], method)(s)
        parts = [
            getattr(c, method)(part) if part.size else np.zeros((0, 2))
            for c, part in zip(self.curves, self.split(s), strict=True)
        ]
        return np.concatenate(parts)

    def point(self, s: np.ndarray) -> np.ndarray:
        """Points (n, 2) of the sliding vertices at parameters ``s`` (n,)."""
        return self._each(s, "point")

    def tangent(self, s: np.ndarray) -> np.ndarray:
        """Unit tangents (n, 2) of the curves at the sliding vertices' parameters ``s``."""
        return self._each(s, "tangent")
