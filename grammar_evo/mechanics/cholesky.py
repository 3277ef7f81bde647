"""Banded Cholesky factorisation assembled straight from element matrices.

On the 3444-DOF benchmark gridshell, reverse Cuthill–McKee on the node graph plus LAPACK's
banded Cholesky (``dpbtrf``, the routine behind ``scipy.linalg.cholesky_banded``) factorises
faster than SuperLU (``splu`` with ``MMD_AT_PLUS_A``, symmetric mode), and it reports a matrix
that is not positive definite, which is how a mechanism shows up. Scattering the element
entries directly into the band skips building and permuting a CSC matrix, which costs more
than the scatter itself. ``analysis/benchmarks/bench_frame.py`` measures the alternatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg.lapack import dpbtrf, dpbtrs
from scipy.sparse.csgraph import reverse_cuthill_mckee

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
    """``S K S = Pᵀ Uᵀ U P``: Jacobi scaling ``S``, bandwidth-reducing permutation ``P``.

    Attributes
    ----------
    order : ndarray of int, shape (n,)
        ``order[i]`` is the unknown eliminated in position ``i``.
    scale : ndarray, shape (n,)
        ``1/sqrt(diag K)`` per unknown; it makes the pivot test independent of units.
    factor : ndarray, shape (bandwidth + 1, n)
        Upper banded Cholesky factor in LAPACK storage.
    """

    order: np.ndarray
    scale: np.ndarray
    factor: np.ndarray

    @property
    def bandwidth(self) -> int:
        return self.factor.shape[0] - 1

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solve ``K x = rhs`` for a vector (n,) or a block of right-hand sides (n, k)."""
        block = rhs.reshape(rhs.shape[0], -1)
        scaled = (self.scale[:, None] * block)[self.order]
        y, _ = dpbtrs(self.factor, scaled, lower=0, overwrite_b=1)
        x = np.empty_like(y)
        x[self.order] = y
        return (self.scale[:, None] * x).reshape(rhs.shape)


def factorise_elements(matrices: np.ndarray, unknowns: np.ndarray, order: np.ndarray
                       ) -> BandedCholesky:
    """Assemble and factorise ``K = Σ_e Pₑᵀ kₑ Pₑ`` in banded form.

    Parameters
    ----------
    matrices : ndarray, shape (m, d, d)
        Symmetric element matrices.
    unknowns : ndarray of int, shape (m, d)
        Unknown index of each element DOF, −1 for an eliminated (fixed) DOF.
    order : ndarray of int, shape (n,)
        Elimination order, a permutation of ``range(n)``.

    Raises
    ------
    SingularMatrixError
        If a diagonal entry is not positive or a scaled pivot is below ``PIVOT_TOL``.
    """
    n = order.size
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)
    slot = np.where(unknowns >= 0, position[unknowns], -1)
    m, d = slot.shape
    rows = np.broadcast_to(slot[:, :, None], (m, d, d))
    cols = np.broadcast_to(slot[:, None, :], (m, d, d))
    upper = (rows >= 0) & (rows <= cols)
    rows, cols, values = rows[upper], cols[upper], matrices[upper]
    on_diagonal = rows == cols
    diag = np.bincount(rows[on_diagonal], values[on_diagonal], minlength=n)
    bad = np.flatnonzero(~(diag > 0))
    if bad.size:
        raise SingularMatrixError("no positive stiffness", int(order[bad[0]]))
    scale = 1.0 / np.sqrt(diag)
    values = values * scale[rows] * scale[cols]
    bandwidth = int(np.max(cols - rows))
    # LAPACK upper band storage ab[bandwidth + i - j, j] = a[i, j], built as its Fortran-ordered
    # transpose so dpbtrf can factorise in place without a copy
    flat = cols * (bandwidth + 1) + (bandwidth + rows - cols)
    band = np.bincount(flat, values, minlength=n * (bandwidth + 1)).reshape(n, bandwidth + 1).T
    factor, info = dpbtrf(band, lower=0, overwrite_ab=1)
    if info > 0:
        # LAPACK reports the (1-based) leading minor that is not positive definite
        raise SingularMatrixError("matrix is not positive definite", int(order[info - 1]))
    pivots = factor[bandwidth] ** 2
    small = np.flatnonzero(~(pivots >= PIVOT_TOL))
    if small.size:
        raise SingularMatrixError(f"scaled pivot {pivots[small[0]]:.3g} below {PIVOT_TOL:g}",
                                  int(order[small[0]]))
    unknown_scale = np.empty(n)
    unknown_scale[order] = scale
    for array in (order, unknown_scale, factor):
        array.setflags(write=False)
    return BandedCholesky(order=order, scale=unknown_scale, factor=factor)


def node_order(n_nodes: int, edges: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Bandwidth-reducing order of the free DOFs from reverse Cuthill–McKee on the node graph.

    Ordering the node graph (6× fewer vertices, 36× fewer entries than the DOF graph) gives the
    same bandwidth at a fraction of the cost; the DOFs of a node stay adjacent.

    Parameters
    ----------
    n_nodes : int
    edges : ndarray of int, shape (m, 2)
    free : ndarray of bool, shape (6 * n_nodes,)

    Returns
    -------
    ndarray of int
        Reduced (free-DOF) indices in elimination order.
    """
    ones = np.ones(2 * len(edges))
    graph = sp.csr_matrix(
        (ones, (np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]])),
        shape=(n_nodes, n_nodes),
    )
    nodes = reverse_cuthill_mckee(graph, symmetric_mode=True)
    reduced = np.full(6 * n_nodes, -1)
    reduced[free] = np.arange(np.count_nonzero(free))
    dofs = reduced[(6 * nodes[:, None] + np.arange(6)).ravel()]
    return dofs[dofs >= 0]
