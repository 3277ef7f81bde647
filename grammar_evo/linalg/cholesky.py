"""Bordered band Cholesky factorisation assembled straight from element matrices.

On the 3444-DOF benchmark gridshell, reverse Cuthill–McKee on the node graph plus LAPACK's
banded Cholesky (``dpbtrf``, the routine behind ``scipy.linalg.cholesky_banded``) factorises
faster than SuperLU (``splu`` with ``MMD_AT_PLUS_A``, symmetric mode), and it reports a matrix
that is not positive definite, which is how a mechanism shows up. Scattering the element
entries directly into the band skips building and permuting a CSC matrix, which costs more
than the scatter itself. ``analysis/benchmarks/bench_frame.py`` measures the alternatives.

A pole's fan makes one node adjacent to dozens: in a band it would double the bandwidth (40
against 21 nodes on the centre-pole pillow), so such hubs form a dense border eliminated last
(see :func:`grammar_evo.linalg.ordering.bordered_order`). Cutting the band into segments of their own
bandwidth was tried and dropped: each junction's dense coupling block costs as much as ``2b``
rows of band, which ate the saving on these 3000-DOF frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs, dpotrf, dtbtrs, dtrtrs

from grammar_evo.linalg.ordering import BorderedOrder

PIVOT_TOL = 1e-12
"""Smallest admissible Cholesky pivot of the unit-diagonal scaled stiffness matrix.

A stable frame's pivots are bounded below by the smallest eigenvalue of the scaled matrix
(around 1e-7 for a cantilever of 100 elements); a rigid-body mode leaves a rounding-level pivot.
"""


class SingularMatrixError(ArithmeticError):
    """The matrix is not positive definite (within ``PIVOT_TOL``) at unknown ``index``."""

    def __init__(self, message: str, index: int):
        super().__init__(message)
        self.index = index


@dataclass(frozen=True, eq=False)
class BandedCholesky:
    """``S K S = Pᵀ Rᵀ R P`` with a bordered-band Cholesky factor ``R = [[U, W], [0, V]]``.

    ``S`` is the Jacobi scaling and ``P`` the elimination order. The first unknowns form a
    band factorised by LAPACK (``U``); the last ``n_border`` ones (the DOFs of hub nodes, see
    :func:`grammar_evo.linalg.ordering.bordered_order`) form a dense border: ``W = U⁻ᵀ C`` couples
    them to the band and ``V`` factorises their Schur complement ``D − WᵀW``.

    Attributes
    ----------
    order : ndarray of int, shape (n,)
        ``order[i]`` is the unknown eliminated in position ``i``.
    scale : ndarray, shape (n,)
        ``1/sqrt(diag K)`` per unknown; it makes the pivot test independent of units.
    factor : ndarray, shape (bandwidth + 1, n - n_border)
        Upper banded Cholesky factor ``U`` of the band in LAPACK storage.
    coupling : ndarray, shape (n - n_border, n_border)
        ``W``.
    border : ndarray, shape (n_border, n_border)
        Upper triangular ``V``.
    """

    order: np.ndarray
    scale: np.ndarray
    factor: np.ndarray
    coupling: np.ndarray
    border: np.ndarray

    @property
    def bandwidth(self) -> int:
        return self.factor.shape[0] - 1

    @property
    def n_border(self) -> int:
        return self.border.shape[0]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solve ``K x = rhs`` for a vector (n,) or a block of right-hand sides (n, k)."""
        block = rhs.reshape(rhs.shape[0], -1)
        scaled = (self.scale[:, None] * block)[self.order]
        if self.n_border == 0:
            y, _ = dpbtrs(self.factor, scaled, lower=0, overwrite_b=1)
        else:
            nb = self.factor.shape[1]
            z, _ = dtbtrs(self.factor, scaled[:nb], uplo="U", trans="T", overwrite_b=1)
            tail, _ = dtrtrs(self.border, scaled[nb:] - self.coupling.T @ z, trans=1,
                             overwrite_b=1)
            tail, _ = dtrtrs(self.border, tail, overwrite_b=1)
            head, _ = dtbtrs(self.factor, z - self.coupling @ tail, uplo="U", overwrite_b=1)
            y = np.vstack([head, tail])
        x = np.empty_like(y)
        x[self.order] = y
        return (self.scale[:, None] * x).reshape(rhs.shape)


def _check_pivots(pivots: np.ndarray, order: np.ndarray) -> None:
    small = np.flatnonzero(~(pivots >= PIVOT_TOL))
    if small.size:
        raise SingularMatrixError(f"scaled pivot {pivots[small[0]]:.3g} below {PIVOT_TOL:g}",
                                  int(order[small[0]]))


def factorise_elements(matrices: np.ndarray, unknowns: np.ndarray, order: np.ndarray,
                       n_border: int = 0) -> BandedCholesky:
    """Assemble and factorise ``K = Σ_e Pₑᵀ kₑ Pₑ`` in bordered-band form.

    Parameters
    ----------
    matrices : ndarray, shape (m, d, d)
        Symmetric element matrices.
    unknowns : ndarray of int, shape (m, d)
        Unknown index of each element DOF, −1 for an eliminated (fixed) DOF.
    order : ndarray of int, shape (n,)
        Elimination order, a permutation of ``range(n)``.
    n_border : int
        How many of the last unknowns of ``order`` form the dense border.

    Raises
    ------
    SingularMatrixError
        If a diagonal entry is not positive or a scaled pivot is below ``PIVOT_TOL``.
    """
    n = order.size
    nb = n - n_border
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)
    slot = np.where(unknowns >= 0, position[unknowns], -1)
    # each element pair of DOFs (i <= j) once, placed in the upper triangle of K
    i, j = np.triu_indices(slot.shape[1])
    a, b = slot[:, i], slot[:, j]
    keep = (a >= 0) & (b >= 0)
    # an off-diagonal pair on one unknown stands for both (i, j) and (j, i)
    values = np.where((a == b) & (i != j), 2.0, 1.0) * matrices[:, i, j]
    a, b, values = a[keep], b[keep], values[keep]
    rows, cols = np.minimum(a, b), np.maximum(a, b)
    on_diagonal = rows == cols
    diag = np.bincount(rows[on_diagonal], values[on_diagonal], minlength=n)
    bad = np.flatnonzero(~(diag > 0))
    if bad.size:
        raise SingularMatrixError("no positive stiffness", int(order[bad[0]]))
    scale = 1.0 / np.sqrt(diag)
    values = values * scale[rows] * scale[cols]
    in_band = cols < nb
    band_rows, band_cols = rows[in_band], cols[in_band]
    bandwidth = int(np.max(band_cols - band_rows, initial=0))
    # LAPACK upper band storage ab[bandwidth + i - j, j] = a[i, j], built as its Fortran-ordered
    # transpose so dpbtrf can factorise in place without a copy
    flat = band_cols * (bandwidth + 1) + (bandwidth + band_rows - band_cols)
    band = np.bincount(flat, values[in_band],
                       minlength=nb * (bandwidth + 1)).reshape(nb, bandwidth + 1).T
    factor, info = dpbtrf(band, lower=0, overwrite_ab=1)
    if info > 0:
        # LAPACK reports the (1-based) leading minor that is not positive definite
        raise SingularMatrixError("matrix is not positive definite", int(order[info - 1]))
    _check_pivots(factor[bandwidth] ** 2, order)
    coupling, border = np.zeros((nb, n_border)), np.zeros((n_border, n_border))
    if n_border:
        to_border = ~in_band & (rows < nb)
        coupling = np.bincount(rows[to_border] * n_border + cols[to_border] - nb,
                               values[to_border], minlength=nb * n_border
                               ).reshape(nb, n_border)
        coupling, _ = dtbtrs(factor, coupling, uplo="U", trans="T", overwrite_b=1)
        within = rows >= nb
        r, c, v = rows[within] - nb, cols[within] - nb, values[within]
        # dpotrf reads the upper triangle only, which is all the entries hold
        schur = np.bincount(r * n_border + c, v, minlength=n_border ** 2)
        schur = schur.reshape(n_border, n_border) - coupling.T @ coupling
        border, info = dpotrf(schur, lower=0, clean=1, overwrite_a=1)
        if info > 0:
            raise SingularMatrixError("matrix is not positive definite",
                                      int(order[nb + info - 1]))
        _check_pivots(np.diag(border) ** 2, order[nb:])
    unknown_scale = np.empty(n)
    unknown_scale[order] = scale
    for array in (order, unknown_scale, factor, coupling, border):
        array.setflags(write=False)
    return BandedCholesky(order=order, scale=unknown_scale, factor=factor, coupling=coupling,
                          border=border)


def dof_order(nodes: BorderedOrder, free: np.ndarray) -> tuple[np.ndarray, int]:
    """Elimination order of the free DOFs from a node order; the DOFs of a node stay adjacent.

    Ordering the node graph (6× fewer vertices, 36× fewer entries than the DOF graph) gives the
    same bandwidth at a fraction of the cost.

    Parameters
    ----------
    nodes : BorderedOrder
        Band nodes in elimination order, then the border nodes.
    free : ndarray of bool, shape (6 * n_nodes,)

    Returns
    -------
    order : ndarray of int
        Reduced (free-DOF) indices in elimination order.
    n_border : int
        Number of free DOFs of the border nodes, the last of ``order``.
    """
    reduced = np.full(free.size, -1)
    reduced[free] = np.arange(np.count_nonzero(free))
    band = reduced[(6 * nodes.band[:, None] + np.arange(6)).ravel()]
    border = reduced[(6 * nodes.border[:, None] + np.arange(6)).ravel()]
    band, border = band[band >= 0], border[border >= 0]
    return np.concatenate([band, border]), int(border.size)
