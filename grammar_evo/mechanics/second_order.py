"""Matrix-free element operators and the second-order (P-Delta) iteration.

The second-order equilibrium ``(K + Kg(N(u))) u = f`` is solved with the factorised linear
stiffness ``K`` as the only factorisation:

* inner: conjugate gradients on ``K + Kg(N)`` with ``N`` frozen, preconditioned by ``K``; a
  direction with ``pᵀ(K + Kg)p <= 0`` proves ``K + Kg(N)`` is not positive definite, i.e. the
  load is above the buckling load for these axial forces;
* outer: ``N`` recomputed from ``u`` whenever the residual has dropped by ``FORCING`` since the
  last update (and always before convergence is declared, so the final residual is that of the
  nonlinear equation), then CG restarts. When the update contracts slowly, as in a shallow
  shell near its limit load, the next ``N`` is extrapolated by Anderson mixing of the past
  updates. Updating ``N`` every CG step instead breaks conjugacy and diverges near buckling.

Residuals are measured in the ``K⁻¹`` norm, which weighs forces and moments consistently.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from grammar_evo.errors import AnalysisError
from grammar_evo.mechanics._frame_kernels import bar_forces, element_products

FORCING = 0.1
"""Inner CG runs until its residual is this fraction of the residual after the last update."""
SLOW = 0.3
"""Axial-force updates that shrink the residual by less than this get Anderson extrapolation."""
DEPTH = 5
"""Number of past axial-force updates Anderson mixing combines."""


class HalfSolver(Protocol):
    """A factorisation ``K = RᵀR`` (up to order and scaling) solved in halves."""

    def half_solve(self, rhs: np.ndarray) -> np.ndarray:
        """``R⁻ᵀ rhs`` (in the factor's order and scaling)."""

    def back_solve(self, half: np.ndarray) -> np.ndarray:
        """``K⁻¹ rhs`` from ``half = half_solve(rhs)``."""


def _readonly_view(array: np.ndarray | None) -> np.ndarray | None:
    if array is None:
        return None
    view = np.ascontiguousarray(array, dtype=float).view()
    view.setflags(write=False)
    return view


class ElementOperators:
    """Products with the element matrices on blocks of reduced vectors (n_free, k).

    Element-side arrays are laid out (m, 12, k); each product is one compiled loop over the
    elements, in local axes (:func:`grammar_evo.mechanics._frame_kernels.element_products`).

    Parameters
    ----------
    element_reduced : ndarray of int, shape (m, 12)
        Reduced DOF index of each element DOF, −1 where fixed.
    n_free : int
        Number of reduced DOFs.
    rotations : ndarray, shape (m, 3, 3)
        Local axes (rows x, y, z), see :func:`grammar_evo.mechanics.elements.local_axes`.
    stiffness : ndarray, shape (m, 10)
        Terms of the local elastic stiffness
        (:func:`grammar_evo.mechanics.elements.stiffness_terms`).
    geometric : ndarray, shape (m, 10) or None
        Terms of the local geometric stiffness per unit axial force
        (:func:`grammar_evo.mechanics.elements.geometric_terms`).
    lengths, axial_rigidity : ndarray, shape (m,)
        Lengths and ``EA``.
    """

    def __init__(
        self,
        element_reduced: np.ndarray,
        n_free: int,
        rotations: np.ndarray,
        stiffness: np.ndarray,
        geometric: np.ndarray | None,
        lengths: np.ndarray,
        axial_rigidity: np.ndarray,
    ):
        self.n_free = n_free
        # fixed DOFs gather from / scatter to a trailing dummy slot
        self.slots = np.ascontiguousarray(
            np.where(element_reduced >= 0, element_reduced, self.n_free), dtype=np.int64
        )
        # read-only views, so that the kernel sees one array type whatever the caller's flags
        self.rotations, self.k, self.g = (
            _readonly_view(a) for a in (rotations, stiffness, geometric)
        )
        # the kernel's forces and geometric terms when a product has no geometric part (unread)
        self._no_forces = np.zeros((len(lengths), 0))
        self.ea = _readonly_view(axial_rigidity)
        x = self.rotations[:, 0, :] * (axial_rigidity / lengths)[:, None]
        self.axial = np.zeros((len(lengths), 12))
        self.axial[:, 0:3] = -x
        self.axial[:, 6:9] = x

    def gather(self, u: np.ndarray) -> np.ndarray:
        """Element DOF values (m, 12, k) of reduced vectors u (n_free, k)."""
        return np.vstack([u, np.zeros((1, u.shape[1]))])[self.slots]

    def _products(self, local: np.ndarray, forces: np.ndarray | None, elastic: bool):
        geometric = forces is not None
        if geometric and self.g is None:
            raise ValueError("these operators have no geometric stiffness (first order)")
        out = np.zeros((self.n_free + 1, local.shape[2]))
        element_products(
            self.slots,
            self.rotations,
            self.k,
            self.g if geometric else self.k,
            np.ascontiguousarray(forces, dtype=float) if geometric else self._no_forces,
            np.ascontiguousarray(local, dtype=float),
            elastic,
            geometric,
            out,
        )
        return out[:-1]

    def axial_forces(self, local: np.ndarray, geometric: bool = False) -> np.ndarray:
        """Axial forces (m, k), tension positive, of element displacements (m, 12, k).

        ``EA·ε`` with ``ε`` the elongation over the length; with ``geometric`` the axial end
        force of ``k + N·kg`` (whose axial term adds ``N·ε``) solved for ``N`` itself,
        ``N = EA·ε/(1 − ε)``, which keeps a compressed column's force equal to its load
        instead of exceeding it by the factor ``1 + P/EA``.
        """
        forces = np.empty((local.shape[0], local.shape[2]))
        bar_forces(self.axial, self.ea, np.ascontiguousarray(local, dtype=float), geometric, forces)
        return forces

    def stiffness(self, u: np.ndarray) -> np.ndarray:
        """``K u`` for reduced vectors u (n_free, k)."""
        return self._products(self.gather(u), None, True)

    def tangent(self, forces: np.ndarray, local: np.ndarray) -> np.ndarray:
        """``(K + Kg(N)) u`` from element displacements (m, 12, k) and forces (m, k)."""
        return self._products(local, forces, True)

    def geometric(self, forces: np.ndarray, local: np.ndarray) -> np.ndarray:
        """``Kg(N) u`` from element displacements (m, 12, k) and forces (m, k)."""
        return self._products(local, forces, False)


def _anderson(inputs: list[np.ndarray], outputs: list[np.ndarray]) -> np.ndarray:
    """Anderson (type II) estimate of the fixed point of ``x -> Φ(x)`` from pairs (x, Φ(x)).

    Each ``x`` and ``Φ(x)`` is a column (m, 1); the result is a column too.
    """
    x, phi = np.hstack(inputs), np.hstack(outputs)
    residual = phi - x
    gamma = np.linalg.lstsq(np.diff(residual, axis=1), residual[:, -1:], rcond=None)[0]
    return phi[:, -1:] - np.diff(phi, axis=1) @ gamma


def solve_second_order(
    ops: ElementOperators,
    factor: HalfSolver,
    f: np.ndarray,
    u_lin: np.ndarray,
    tol: float,
    max_iter: int,
    update_axial: bool,
    case: int = 0,
) -> tuple[np.ndarray, int, bool]:
    """Second-order displacements of one load case.

    Parameters
    ----------
    ops : ElementOperators
    factor : HalfSolver
        The factorised linear stiffness ``K = RᵀR``, on (n_free, 1) blocks.
    f, u_lin : ndarray, shape (n_free,)
        Reduced load and first-order displacements.
    tol, max_iter, update_axial
        As in :func:`grammar_evo.mechanics.frame.analyse`.
    case : int
        Load case number, for error messages.

    Returns
    -------
    u : ndarray, shape (n_free,)
    iterations : int
        Back-substitutions spent: each measures a residual by its forward half,
        ``‖r‖²_{K⁻¹} = ‖R⁻ᵀr‖²``, and completes the back half only if the preconditioned
        residual becomes a search direction (not after the last CG step before an axial-force
        update, nor at convergence).
    converged : bool
    """
    reference = float(f @ u_lin)
    if reference <= 0.0:
        return u_lin, 0, True

    def measure(r: np.ndarray) -> tuple[np.ndarray, float, float]:
        half = factor.half_solve(r)
        rz = float(half[:, 0] @ half[:, 0])
        return half, rz, float(np.sqrt(rz / reference))

    def refreeze(r: np.ndarray, old: np.ndarray, new: np.ndarray):
        """Residual and its preconditioned measures after switching the forces old → new."""
        r = r - ops.geometric(new - old, u_local)
        return (r, *measure(r))

    u = u_lin[:, None].copy()
    u_local = ops.gather(u)
    forces = ops.axial_forces(u_local, geometric=update_axial)
    r = f[:, None] - ops.tangent(forces, u_local)
    half, rz, error = measure(r)
    count = 1
    anchor = error
    plain = [error]  # residuals right after each plain axial-force update
    current = True  # the forces are those of u, so the residual is the nonlinear one
    extrapolated = False  # the forces are an Anderson extrapolation
    history_in: list[np.ndarray] = []
    history_out: list[np.ndarray] = []
    p = None  # the search direction, set from the preconditioned residual when needed
    while True:
        if not np.isfinite(error):
            raise AnalysisError(
                f"load case {case}: second-order iteration diverged after "
                f"{count} iterations: non-finite residual"
            )
        if current and error <= tol:
            return u[:, 0], count, True
        if count >= max_iter:
            return u[:, 0], count, False
        if p is None:
            # (a restart: conjugacy begins again from the preconditioned residual)
            p = factor.back_solve(half)
        p_local = ops.gather(p)
        q = ops.tangent(forces, p_local)
        curvature = float(p[:, 0] @ q[:, 0])
        if not curvature > 0.0:
            if not extrapolated:
                raise AnalysisError(
                    f"load case {case}: second-order iteration diverged after "
                    f"{count} iterations: load above the buckling load "
                    "(K + Kg(N) is not positive definite)"
                )
            # the extrapolated forces overshot: return to plain updates from here on
            new_forces = ops.axial_forces(u_local, geometric=True)
            r, half, rz, error = refreeze(r, forces, new_forces)
            forces = new_forces
            count += 1
            current, extrapolated, anchor = True, False, error
            history_in, history_out, plain = [], [], [error]
            p = None
            continue
        alpha = rz / curvature
        u = u + alpha * p
        u_local = u_local + alpha * p_local
        r = r - alpha * q
        half, rz_new, error = measure(r)
        count += 1
        current = not update_axial
        if not (update_axial and error <= max(tol, FORCING * anchor) and count < max_iter):
            if not (current and error <= tol) and count < max_iter:
                p = factor.back_solve(half) + (rz_new / rz) * p
            rz = rz_new
            continue
        outcome = ops.axial_forces(u_local, geometric=True)
        history_in = [*history_in[-DEPTH:], forces]
        history_out = [*history_out[-DEPTH:], outcome]
        r, half, rz, error = refreeze(r, forces, outcome)
        forces = outcome
        count += 1
        current, extrapolated = True, False
        plain.append(error)
        # extrapolate only a consistently slow contraction, not one noisy update
        slow = len(plain) > 2 and min(plain[-1] / plain[-2], plain[-2] / plain[-3]) > SLOW
        if slow and error > tol and count < max_iter:
            extrapolation = _anderson(history_in, history_out)
            r, half, rz, error = refreeze(r, forces, extrapolation)
            forces = extrapolation
            count += 1
            current, extrapolated = False, True
        anchor = error
        # new axial forces change the operator, so conjugacy restarts
        p = None
