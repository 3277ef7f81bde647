"""The Newton corrections of the planarisation's Gauss–Newton steps (see
:mod:`grammar_evo.geometry.planarise`).

The Hessian of the Lagrangian adds the constraints' curvature ``Σ μ_q ∇²c_q`` to the weights
``W``; the correction of a Gauss–Newton step towards the Newton step is found by projected
conjugate gradients in the null space of the constraints' Jacobian ``J`` (Gould, Hribar and
Nocedal 2001), preconditioned by ``W`` through the factorisation of ``J W⁻¹ Jᵀ`` the
Gauss–Newton step made, in a trust region (Steihaug). The curvature's products run quad by
quad over the pair vectors of each quad's 12 × 12 block, and the Jacobian is a CSR matrix of
fixed pattern; the products and the iteration's vector updates are compiled loops
(:mod:`grammar_evo.geometry._planar_kernels`), the projections' solves LAPACK's.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbtrs

from grammar_evo.geometry import _planar_kernels as _kernels

NEWTON_ITERATIONS = 50
"""Cap on the conjugate-gradient iterations of one Newton step."""
NEWTON_FORCING = 0.1
"""Largest residual reduction asked of a Newton step's conjugate gradients."""


class NewtonCorrection:
    """The curvature and the trust-region Newton corrections of the planarity constraints
    ``system`` (a ``planarise._Constraints``: its quads, incidences of moved vertices grouped
    by vertex, Jacobian rows and elimination order), laid out once for all steps."""

    def __init__(self, system):
        # the curvature Σ_q μ_q ∇²det_q, det_q = a · (b × c) with the edges a, b, c from
        # corner 0 to corners 1, 2, 3: the volume is affine in each corner, so the blocks of
        # a corner with itself vanish; block (i, j) is the cross-product matrix of a pair
        # vector w_ij (_planar_kernels.pair_vectors), with w_ji = -w_ij; its products run
        # quad by quad over this layout
        where = np.full(system.n, -1, dtype=np.int64)
        where[system.moved] = np.arange(system.moved.size)
        self._curvature = (system.quads_t, where)
        self._jacobian = self._jacobian_layout(system)
        # the elimination position of each Jacobian entry's constraint, for its scale
        self.position_by_row = system.position[system.row[self._jacobian[0]]]
        # the weights over the moved vertices' coordinates, flat as the iteration's vectors
        self.inv_weight = np.tile(system.inv_moved_weight, 3)
        self.weight = 1.0 / self.inv_weight

    def _jacobian_layout(self, system) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The order of the incidences by row of the Jacobian and that Jacobian as CSR arrays
        ``(indptr, indices, data)`` to be given values, its rows in the factorisation's
        elimination order (so that the projections solve with its band directly)."""
        m = system.active.size
        by_row = np.argsort(system.position[system.row], kind="stable")
        columns = (np.arange(3)[:, None] * system.moved.size + system.group[by_row]).T
        indptr = np.r_[0, np.cumsum(3 * np.bincount(system.row, minlength=m)[system.order])]
        matrix = (
            indptr.astype(np.int64),
            columns.reshape(-1).astype(np.int64),
            np.empty(columns.size),
        )
        return by_row, matrix

    def correction(
        self,
        d0: np.ndarray,
        mu: np.ndarray,
        g: np.ndarray,
        edges: np.ndarray,
        band: np.ndarray,
        unit: np.ndarray,
        radius: float,
    ) -> np.ndarray:
        """The correction ``e`` (``J e = 0``) of the Gauss–Newton step ``d0`` (3, moved)
        towards the solution of ``(W + M) (d0 + e) + Jᵀ λ' = W (start - y)``, ``M`` the
        constraints' curvature weighted by the multipliers ``mu`` at the quads' ``edges`` (3,
        3, k), ``g`` the constraints' gradients at the
        incidences and ``band`` the upper band factor of ``J W⁻¹ Jᵀ`` scaled by ``unit`` (by
        elimination position), within a trust region ``|e|_W <= radius`` (Steihaug's
        conjugate gradients: a direction of non-positive curvature, or one leaving the
        region, is followed to its boundary). Near a saddle or a nearly flat valley the
        Newton step is far longer than the Gauss–Newton one and would leap to another,
        farther planar mesh.

        Returns
        -------
        ndarray, shape (3, moved)
        """
        weight, inv = self.weight, self.inv_weight
        curvature = self._curvature
        by_row, jacobian = self._jacobian
        # the vectors of the iteration are flat, (3 · moved,), as the matrices take them;
        # the projection of r is z = W⁻¹ r minus its part in the range of W⁻¹ Jᵀ, u holds it
        # (the Jacobian scaled as the factorisation scales the unknowns: (S J) u is the
        # right-hand side it solves for, and (S J)ᵀ the map back)
        pairs, r, u, right = _kernels.newton_start(
            mu, edges, g, by_row, self.position_by_row, unit, jacobian, inv, curvature,
            d0.reshape(-1),
        )  # fmt: skip

        def to_boundary(e: np.ndarray, p: np.ndarray) -> np.ndarray:
            # the τ >= 0 with |e + τ p|_W = radius
            pp, ep = float(np.vdot(p, weight * p)), float(np.vdot(e, weight * p))
            ee = float(np.vdot(e, weight * e))
            tau = (np.sqrt(max(ep * ep + pp * (radius2 - ee), 0.0)) - ep) / pp
            return (e + tau * p).reshape(3, -1)

        radius2 = radius * radius
        e, p = np.zeros(d0.size), np.zeros(d0.size)
        t, _ = dpbtrs(band, right, lower=0, overwrite_b=1)
        rz = rz0 = _kernels.cg_direction(jacobian, inv, u, t, r, p, 1.0)
        for _ in range(NEWTON_ITERATIONS):
            if not rz > NEWTON_FORCING**2 * rz0:
                break
            outside, right = _kernels.cg_step(
                pairs, curvature, weight, inv, jacobian, e, p, r, u, rz, radius2
            )
            if outside:
                return to_boundary(e, p)
            t, _ = dpbtrs(band, right, lower=0, overwrite_b=1)
            rz = _kernels.cg_direction(jacobian, inv, u, t, r, p, rz)
        return e.reshape(3, -1)
