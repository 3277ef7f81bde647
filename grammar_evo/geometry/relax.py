"""Relaxation: area-weighted Laplacian smoothing with the boundary sliding on a curve, in
plan or on a surface patch.

The outer boundary loop is placed on the curve (:func:`~grammar_evo.geometry.boundary.
place_boundary`), then the mesh is smoothed to the fixed point of area-weighted Laplacian
smoothing: every free vertex at the area-weighted mean ``Σ A_f c_f / Σ A_f`` of the centroids
``c_f`` of its faces, every sliding boundary vertex where the tangential part of the move to
that mean vanishes, never past the pinned vertices on either side of it. Holes (other
boundary loops) stay where they are.

Plain Jacobi smoothing needs over a thousand sweeps at 500 faces to settle within a millimetre
(its slow modes are global), so :func:`relax` iterates a better map to the same fixed point:
one exact solve of the frozen-area equations over the interior and the sliding boundary
together (:mod:`grammar_evo.geometry.smoothing`; solving them in turn leaves the pattern
sliding round the curve a slow mode), damped (undamped, area weighting makes the step
overshoot and oscillate) and accelerated by Anderson mixing of the last few iterates. The
factors are refreshed with the current areas on a schedule only: a stale factor makes a
quasi-Newton step with the same fixed point.

Given a surface (a height field over the plan, like the pillow's Bézier patch), the mesh is
relaxed on it (Oval et al., section 3.2.2: surface mapping and relaxation): the weights are
the 3D face areas of the mapped mesh and a vertex is at rest where the move to the 3D
area-weighted mean of its face centroids is normal to the surface (see
:mod:`grammar_evo.geometry.smoothing`). The unknowns are the plan positions, so every
iterate lies on the surface: lifting a plan point is its (exact) projection onto the patch.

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

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.anderson import AndersonMixer
from grammar_evo.geometry.areas import signed_plan_areas
from grammar_evo.geometry.boundary import place_boundary, slide_bounds
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.smoothing import SmoothingSystem
from grammar_evo.geometry.surface import BezierPatch

_REFRESH = frozenset({1, 2, 3, 5, 8, 13, 21, 34, 55, 89})
"""Iterations that refactorise the interior equations with the current weights."""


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
        Whether the tolerance was met within the budget.
    residual : float
        Largest vertex move of the last undamped step, in length units.
    loop : ndarray of int
        The outer boundary loop placed on the curve, counter-clockwise in plan.
    params : ndarray
        Arc-length parameters of the ``loop`` vertices, unwrapped.
    corners : ndarray of int
        Dense vertices put on the curve corners, in the curve's corner order.
    pinned : ndarray of int
        Dense vertices that did not move along the curve (corners and ``pinned``).
    inverted : ndarray of int
        Faces whose plan orientation is reversed, or that collapsed (see
        :func:`orientation_defects`).
    concave : ndarray of int
        Faces, not inverted, with a reflex corner.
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


def orientation_defects(
    xy: np.ndarray, mesh: DenseMesh, tol: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(inverted, concave)`` face indices of a counter-clockwise plan mesh.

    A face is inverted when its signed area is at most ``tol`` × the mean face area or one of
    its edges is at most ``tol`` × the mean edge length (it collapsed); concave when it is not
    inverted but a corner turns clockwise by more than ``tol`` radians. A triangle is never
    concave.
    """
    area = signed_plan_areas(xy, mesh.faces)
    p = xy[mesh.faces]
    e_out = np.roll(p, -1, axis=1) - p
    length = np.hypot(e_out[..., 0], e_out[..., 1])
    length[mesh.is_triangle, 2] = np.inf  # the padding edge (c, c)
    finite = length[np.isfinite(length)]
    collapsed = (length <= tol * (finite.mean() if finite.size else 1.0)).any(axis=1)
    inverted = (area <= tol * (np.abs(area).mean() if area.size else 1.0)) | collapsed
    e_in = np.roll(e_out, 1, axis=1)
    cross = e_in[..., 0] * e_out[..., 1] - e_in[..., 1] * e_out[..., 0]
    size = np.hypot(e_in[..., 0], e_in[..., 1]) * np.hypot(e_out[..., 0], e_out[..., 1])
    reflex = (cross < -tol * size).any(axis=1) & ~mesh.is_triangle
    return np.flatnonzero(inverted), np.flatnonzero(reflex & ~inverted)


def relax(
    mesh: DenseMesh,
    curve: BoundaryCurve,
    config: RelaxConfig = RelaxConfig(),
    pinned: Sequence[int] = (),
    surface: BezierPatch | None = None,
) -> RelaxResult:
    """Return the relaxation of ``mesh`` with its outer boundary sliding on ``curve``, in plan
    or, given ``surface``, on that surface.

    Parameters
    ----------
    mesh : DenseMesh
        A densified mesh (its coarse vertices must be known).
    curve : BoundaryCurve
    config : RelaxConfig
    pinned : sequence of int
        Dense vertices of the outer loop that stay where they are placed on the curve (in
        addition to the corner vertices).
    surface : BezierPatch, optional
        Relax on this height field (3D areas; the result lies on it) instead of in plan.

    Raises
    ------
    GeometryError
        From :func:`~grammar_evo.geometry.boundary.place_boundary`, for a pinned vertex off
        the outer loop, or when the smoothing equations are singular. Inverted faces and a
        spent budget are reported in the result, not raised.
    """
    loop, params, corner_ids = place_boundary(mesh, curve, config.corner_vertices)
    pinned = np.asarray(pinned, dtype=np.int64).reshape(-1)
    on_loop = np.isin(pinned, loop)
    if not on_loop.all():
        raise GeometryError(
            f"pinned vertex {int(pinned[~on_loop][0])} is not on the outer boundary"
        )
    anchors = np.isin(loop, np.concatenate([corner_ids, pinned]))
    slide = ~anchors
    lo, hi = slide_bounds(params, anchors, curve.length)
    lo, hi = lo[slide], hi[slide]
    system = SmoothingSystem(mesh, loop[slide])
    xy = mesh.vertices[:, :2].copy()
    xy[loop] = curve.point(params)
    nf = system.free.size

    def unpack(z: np.ndarray) -> np.ndarray:
        out = xy.copy()
        out[system.free] = z[: 2 * nf].reshape(nf, 2)
        out[system.sliding] = curve.point(z[2 * nf :])
        return out

    def lift(at: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The points the energy is measured on and their surface slopes (None in plan)."""
        if surface is None:
            return at, None
        # a vertex the mixing pushes past the boundary is measured at the patch's edge (were
        # it left there, its faces would be found inverted)
        height, slopes = surface.height_and_slopes(surface.clamp(at))
        return np.column_stack([at, height]), slopes

    factors = [None, None]

    def step(z: np.ndarray, refresh: bool) -> np.ndarray:
        """One joint solve of the interior and the sliding boundary from the state ``z``,
        with the factors of the current weights if ``refresh``, else the last ones."""
        at = unpack(z)
        points, slopes = lift(at)
        w = system.weights(points)
        s = z[2 * nf :]
        tangents = curve.tangent(s)
        gradient = system.plan_gradient(points, w, slopes)
        if refresh:
            interior = system.interior_factor(w)
            factors[:] = interior, system.coupled_factor(w, tangents, interior)
        move, shift = system.coupled_step(gradient, tangents, *factors)
        free = (np.take(at, system.free, 0) + move).reshape(-1)
        return np.concatenate([free, np.clip(s + shift, lo, hi)])

    z = np.concatenate([np.take(xy, system.free, 0).reshape(-1), params[slide]])
    stop = config.tolerance * curve.length
    mixer = AndersonMixer(config.history)
    done, residual, best = 0, np.inf, np.inf
    try:
        while done < config.iterations:
            done += 1
            # the weights settle after the first few steps: refactorising after that only
            # costs time (the fixed point does not depend on the factor used)
            g = step(z, done in _REFRESH)
            residual = float(np.abs(g - z).max(initial=0.0))
            if residual <= stop:
                z = g
                break
            if residual > 10.0 * best:
                # the mixing went astray: restart it from the plain damped step
                mixer.reset()
            best = min(best, residual)
            g = z + config.damping * (g - z)
            z = mixer.mix(z, g)
            z[2 * nf :] = np.clip(z[2 * nf :], lo, hi)
    except np.linalg.LinAlgError as err:
        raise GeometryError(f"the smoothing equations are singular: {err}") from err
    xy = unpack(z)
    params = params.copy()
    params[slide] = z[2 * nf :]
    height = np.zeros(len(xy)) if surface is None else surface.height(surface.clamp(xy))
    relaxed = mesh.with_vertices(np.column_stack([xy, height]))
    inverted, concave = orientation_defects(xy, relaxed)
    return RelaxResult(
        mesh=relaxed,
        iterations=done,
        converged=residual <= stop,
        residual=residual,
        loop=loop,
        params=params,
        corners=corner_ids,
        pinned=loop[anchors],
        inverted=inverted,
        concave=concave,
    )
