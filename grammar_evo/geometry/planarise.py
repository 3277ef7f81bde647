"""Planarisation of the quads of a dense mesh: the nearest mesh with planar quads.

The paper's procedure (section 3.1.2) projects each quad onto its least-squares plane and
merges the copies of each vertex at their mean, again and again. That is alternating
projection between the product of the planar-quad sets and the subspace where the copies of a
vertex agree; near its limit it converges to the point of the intersection nearest the start
in the norm ``Σ_v m_v |y_v - x_v|²`` (von Neumann's theorem for subspaces), ``m_v`` the number
of quads at vertex ``v``. But it converges linearly and slowly: with the boundary held, 100
iterations leave millimetres of warp and 10⁴ still do not reach 0.1 mm on every design, so the
deviation and the curvature it leaves measure the iteration budget.

:func:`planarise` solves for that limit directly: ``min Σ_v m_v |y_v - x_v|²`` subject to one
planarity constraint per quad, from the start ``x``: a few Gauss–Newton steps (each the
least-norm correction of the linearised constraints, one banded Cholesky solve of the quads' ``J
W⁻¹ Jᵀ``), then Newton steps that add the constraints' curvature, solved by conjugate gradients
preconditioned with that same factorisation, in a trust region. The constraint of quad ``p0 p1
p2 p3`` is the signed distance between the lines of its diagonals, ``det(p1 - p0, p2 - p0, p3 -
p0) / |d1 × d2|`` (the ``dL`` of the curvature metric). Fixed vertices stay put; triangles are
planar and take no part. Where the constraints cannot all be met (a quad of four fixed vertices
off a plane, or contradictory constraints) the regularised steps settle on a least-squares
compromise and the warp left is reported. The constraints are not convex: where a quad has three
held vertices on a planar boundary, its plane is that of the boundary, and so, one after
another, are those of its neighbours along it; such designs may have several nearby planar
meshes (a symmetric design's symmetric one can be a saddle between two mirrored minima), of
which the steps find the one their path leads to. The trust region keeps the Newton steps on
that path, and their negative-curvature test off the saddles.

The warp left is measured by :func:`grammar_evo.geometry.planes.quad_warps`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from grammar_evo.geometry import _planar_kernels as _kernels
from grammar_evo.geometry.anderson import AndersonMixer
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.planar_newton import NewtonCorrection
from grammar_evo.geometry.planes import quad_planes, quad_warps
from grammar_evo.linalg.cholesky import PIVOT_TOL, BandedPattern
from grammar_evo.linalg.ordering import rcm_order

__all__ = ["PlanariseConfig", "PlanariseResult", "planarise", "quad_planes", "quad_warps"]

_HISTORY = 6
"""Iterates mixed by the Anderson acceleration of the Gauss–Newton steps."""
_GAUSS_NEWTON_STEPS = 3
"""Fewest mixed Gauss–Newton steps before the curvature of the constraints enters the steps."""
_NEWTON_START = 3e-4
"""Newton steps start once a mixed Gauss–Newton step moves no vertex more than this times the
diagonal of the bounding box: farther out the multipliers, hence the curvature, are poor."""
_NEWTON_END = 1e-7
"""Nor below this times the diagonal: a few more of those steps finish the job for less than
setting up the Newton steps costs."""
_FAST = 0.1
"""Mixed Gauss–Newton steps that shrink faster than this per step go on without Newton's."""
_DIVERGED = 1e3
"""A Gauss–Newton step this many times the shortest so far ends the Newton steps."""
_TRUST = (2.5, 1.0, 32.0)
"""Trust region of the Newton corrections, in the W-norm relative to their Gauss–Newton step:
the first, and the bounds of its adaptation (doubled after a Newton step that shortens the
next Gauss–Newton step, halved after one that lengthens it)."""


@dataclass(frozen=True)
class PlanariseConfig:
    """Parameters of :func:`planarise`.

    Attributes
    ----------
    iterations : int
        Budget of steps (the gridshell designs reach the step tolerance in 5 to 35, a few of
        the scalable family's in up to 50; a design still moving when the budget is spent,
        such as one whose panels cannot all be made planar with the boundary held, reports
        its warp).
    tolerance : float
        Accepted warp (length units): the result is ``converged`` when every quad vertex is
        within ``tolerance`` of its face's least-squares plane.
    step_tolerance : float
        The steps stop once one moves no vertex more than ``step_tolerance`` × the diagonal
        of the mesh's bounding box (the default, 1e-10, is 2 nm on the gridshell).
    fix_boundary : bool
        Keep the boundary vertices (the supports) where they are.
    """

    iterations: int = 60
    tolerance: float = 1e-4
    step_tolerance: float = 1e-10
    fix_boundary: bool = True

    def __post_init__(self) -> None:
        if self.iterations < 0 or int(self.iterations) != self.iterations:
            raise ValueError(f"iterations must be a non-negative integer, got {self.iterations}")
        if not self.tolerance >= 0:
            raise ValueError(f"tolerance must be non-negative, got {self.tolerance}")
        if not self.step_tolerance >= 0:
            raise ValueError(f"step_tolerance must be non-negative, got {self.step_tolerance}")


@dataclass(frozen=True, eq=False)
class PlanariseResult:
    """Outcome of :func:`planarise`.

    Attributes
    ----------
    mesh : DenseMesh
        The planarised mesh.
    iterations : int
        Gauss–Newton steps taken.
    planarity : float
        Largest distance of a quad vertex to its face's least-squares plane at the end: the
        warp left.
    converged : bool
        Whether ``planarity <= tolerance``.
    deviation : float
        Mean distance moved by the vertices (all of them, fixed ones moving 0).
    """

    mesh: DenseMesh
    iterations: int
    planarity: float
    converged: bool
    deviation: float


class _Constraints:
    """The planarity constraints of ``quads`` over the ``moving`` vertices (weights
    ``weight``), with the pattern of ``J W⁻¹ Jᵀ`` (quads coupled through a shared moving
    vertex)."""

    def __init__(self, quads: np.ndarray, moving: np.ndarray, weight: np.ndarray):
        quads = np.asarray(quads, dtype=np.int64)  # the kernels' one signature
        self.quads_t = np.ascontiguousarray(quads.T)  # (4, k)
        k = len(quads)
        corner_moves = moving[quads]
        active = np.flatnonzero(corner_moves.any(axis=1))
        self.active = active
        index = np.full(k, -1, dtype=np.int64)
        index[active] = np.arange(active.size)
        # the incidences (quad, corner) of moving vertices, grouped by vertex
        face, corner = np.nonzero(corner_moves)
        vertex = quads[face, corner]
        by_vertex = np.argsort(vertex, kind="stable")
        face, corner, vertex = face[by_vertex], corner[by_vertex], vertex[by_vertex]
        self.face, self.vertex = face, vertex
        self.slot = corner * k + face  # into a (4, k) array flattened
        first = np.flatnonzero(np.r_[True, vertex[1:] != vertex[:-1]])
        size = np.diff(np.r_[first, vertex.size])
        group_size = np.repeat(size, size)
        # every ordered pair of incidences at one vertex: incidence i with each of its group
        left = np.repeat(np.arange(vertex.size), group_size)
        offset = np.arange(left.size) - np.repeat(np.cumsum(group_size) - group_size, group_size)
        right = np.repeat(first, size)[left] + offset
        m = active.size
        rows, cols = index[face[left]], index[face[right]]
        # each coupling comes in both directions: one (half the entries) gives the same order
        half = rows < cols
        order = rcm_order(m, rows[half], cols[half])
        # the factorisation reads one triangle only: of each pair of incidences and its mirror
        # keep the one in the upper triangle of the elimination order (half the products)
        position = np.empty(m, dtype=np.int64)
        position[order] = np.arange(m)
        upper = np.flatnonzero(position[rows] <= position[cols])
        left, right, rows, cols = left[upper], right[upper], rows[upper], cols[upper]
        self.left, self.right = left, right
        self.inv_weight = 1.0 / weight[vertex[left]]
        self.row = index[face]
        # the pattern of J W⁻¹ Jᵀ: the products, then the diagonal's ridge
        self.rows, self.cols = np.r_[rows, np.arange(m)], np.r_[cols, np.arange(m)]
        self.order, self.position = order, position
        self.band_rows = position[self.rows]  # the pattern's entries by position
        self.band_cols = position[self.cols]
        self.bandwidth = int(np.max(self.band_cols - self.band_rows, initial=0))
        self.moved, self.first = vertex[first], first
        self.group = np.repeat(np.arange(first.size), size)  # moved vertex of each incidence
        self.inv_moved_weight = 1.0 / weight[self.moved]
        self.n = len(moving)
        self._values = np.empty(left.size + m)  # the factorisation's input, filled per step
        self._newton: NewtonCorrection | None = None  # laid out at the first Newton step

    def gradients(self, xyz_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values (k,) and gradients (3, 4 k) at ``xyz_t`` (3, n): the gradient
        of corner ``j`` of quad ``f`` in column ``j k + f`` (row-scaled by the diagonals'
        cross product, frozen)."""
        values, grads, self.edges, self.scale = _kernels.constraint_gradients(xyz_t, self.quads_t)
        return values, grads

    def factorise(self, band: np.ndarray, unit: np.ndarray, ok: bool) -> np.ndarray:
        """The upper band factor (LAPACK storage) of the scaled ``J W⁻¹ Jᵀ`` from its band
        (n, w + 1) and scale ``unit`` (by elimination position) as
        ``_planar_kernels.linearise`` lays them out (``ok`` if the diagonal is positive),
        and the scale.

        Raises
        ------
        SingularMatrixError
            From :meth:`BandedPattern.factorise` (naming the constraint), if a diagonal entry
            is not positive, LAPACK finds the matrix not positive definite or a scaled pivot
            is below ``PIVOT_TOL``.
        """
        w = band.shape[1] - 1
        if ok:
            factor, info = dpbtrf(band.T, lower=0, overwrite_ab=1)
            ok = info == 0 and bool((factor[w] ** 2 >= PIVOT_TOL).all())
        if not ok:
            # the pattern's factorisation meets the same failure and names its constraint
            pattern = BandedPattern(self.active.size, self.rows, self.cols, order=self.order)
            cholesky = pattern.factorise(self._values)
            factor, unit = cholesky.factor, cholesky.scale[self.order]
        return factor, unit

    def step(
        self, y_t: np.ndarray, start_t: np.ndarray, trust: float = 0.0
    ) -> tuple[np.ndarray, float]:
        """The iterate after ``y_t`` (3, n) on the moving vertices, and the W-norm of the
        Gauss–Newton step from ``y_t``.

        With ``trust`` 0, the Gauss–Newton iterate ``start - W⁻¹ Jᵀ λ`` with
        ``J W⁻¹ Jᵀ λ = c(y) + J (start - y)``. Otherwise that step is corrected towards the
        Newton step, whose Hessian adds the constraints' curvature ``Σ μ_q ∇²c_q`` to ``W``
        (``μ = λ``, the Gauss–Newton multipliers): projected conjugate gradients in the null
        space of ``J`` (Gould, Hribar and Nocedal 2001), preconditioned by ``W`` through the
        factorisation already made, until the residual has shrunk by :data:`NEWTON_FORCING`
        or the correction reaches ``trust`` times the Gauss–Newton step.
        """
        c, grads = self.gradients(y_t)
        # the band as BandedPattern.factorise lays it out, without its per-call overhead
        g, rhs, band, unit, ok = _kernels.linearise(
            c, grads, y_t, start_t, self.slot, self.vertex, self.active, self.row,
            self.left, self.right, self.inv_weight, self._values, self.band_rows,
            self.band_cols, self.bandwidth,
        )  # fmt: skip
        factor, unit = self.factorise(band, unit, ok)
        m = self.active.size
        # λ = S (S A S)⁻¹ S rhs, in elimination order
        scaled, _ = dpbtrs(factor, unit * rhs[self.order], lower=0, overwrite_b=1)
        lam = np.empty(m)
        lam[self.order] = unit * scaled
        moved, d0, size = _kernels.moves(
            g, lam, self.row, self.first, self.moved, start_t, y_t, self.inv_moved_weight
        )
        if trust > 0:
            mu = np.zeros(len(self.scale))
            mu[self.active] = lam * self.scale[self.active]
            if self._newton is None:
                self._newton = NewtonCorrection(self)
            moved += self._newton.correction(d0, mu, g, self.edges, factor, unit, trust * size)
        out = start_t.copy()
        out[:, self.moved] = moved
        return out, float(size)


def planarise(
    mesh: DenseMesh, config: PlanariseConfig = PlanariseConfig(), fixed: np.ndarray | None = None
) -> PlanariseResult:
    """Return the nearest mesh to ``mesh`` whose quads are planar (see the module docstring).

    The first :data:`_GAUSS_NEWTON_STEPS` Gauss–Newton iterates are Anderson-mixed (the
    mixing restarted whenever a step grows); Newton steps follow, with the constraints'
    curvature in a trust region (see :meth:`_Constraints.step`). The plain Gauss–Newton
    iteration contracts by ``1 - θ`` along each eigenvector of the reduced Hessian relative to
    ``W``; on the gridshell designs ``θ`` spans 0.04 to 2.1, so some modes crawl and others
    oscillate with growing amplitude, and 40 mixed steps left several designs short of the
    solution. Newton steps reach 1e-10 of the mesh size in 5 to 20 steps. Should they run
    away (constraints that cannot all be met), the iteration returns to the iterate closest
    to a solution and continues on mixed Gauss–Newton steps.

    Parameters
    ----------
    mesh : DenseMesh
    config : PlanariseConfig
    fixed : ndarray of bool, shape (n,), optional
        Vertices that must not move; by default the boundary if ``config.fix_boundary``.

    Returns
    -------
    PlanariseResult
        Its ``planarity`` is the warp left; ``converged`` tells whether it is within the
        tolerance.
    """
    n = mesh.n_vertices
    if fixed is None:
        fixed = mesh.boundary_mask if config.fix_boundary else np.zeros(n, dtype=bool)
    quads = np.ascontiguousarray(mesh.faces[~mesh.is_triangle])
    count = np.bincount(quads.reshape(-1), minlength=n).astype(float)
    moving = (count > 0) & ~np.asarray(fixed, dtype=bool)
    start = mesh.vertices
    y = start
    done = 0
    if quads.size and moving.any() and config.iterations:
        system = _Constraints(quads, moving, count)
        start_t = np.ascontiguousarray(start.T)
        stop = config.step_tolerance * float(np.linalg.norm(np.ptp(start, axis=0)))
        mixer = AndersonMixer(_HISTORY)
        y_t, best = start_t, np.inf
        diagonal = float(np.linalg.norm(np.ptp(start, axis=0)))
        trust, previous, closest = _TRUST[0], np.inf, (np.inf, y_t)
        newton, allowed, moved, before = False, True, np.inf, np.inf
        while done < config.iterations:
            newton = newton or (
                allowed
                and done >= _GAUSS_NEWTON_STEPS
                and _NEWTON_END * diagonal < moved <= _NEWTON_START * diagonal
                and moved > _FAST * before
            )
            done += 1
            after, size = system.step(y_t, start_t, trust if newton else 0.0)
            if newton and size > _DIVERGED * closest[0]:
                # the Newton steps are running away (constraints that cannot all be met):
                # back to the iterate closest to a solution, on mixed Gauss–Newton steps
                newton, allowed, y_t, moved = False, False, closest[1], np.inf
                mixer.reset()
                continue
            if size < closest[0]:
                closest = (size, y_t)
            if newton:
                # the Gauss–Newton step measures how far the last Newton step left to go
                grow = size < previous
                trust = min(2.0 * trust, _TRUST[2]) if grow else max(0.5 * trust, _TRUST[1])
            previous = size
            before, moved = moved, float(np.abs(after - y_t).max())
            if moved <= stop or newton:
                y_t = after
                if moved <= stop:
                    break
                continue
            if moved > best:
                # the mixing went astray: restart it from the plain step (the constraints
                # are not convex: mixing through a growing step can leap to another, farther
                # planar mesh)
                mixer.reset()
            best = min(best, moved)
            y_t = mixer.mix(y_t.reshape(-1), after.reshape(-1)).reshape(3, n)
        y = np.ascontiguousarray(y_t.T)
    warp = float(quad_warps(y, quads).max(initial=0.0))
    move = np.linalg.norm(y - start, axis=1)
    return PlanariseResult(
        mesh=mesh.with_vertices(y),
        iterations=done,
        planarity=warp,
        converged=warp <= config.tolerance,
        deviation=float(move.mean()) if n else 0.0,
    )
