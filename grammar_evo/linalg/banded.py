"""Sparse symmetric positive definite solves by reverse Cuthill–McKee and banded Cholesky.

The dense meshes here are planar graphs of a few hundred vertices: after an RCM ordering their
Laplacian-like matrices have a band of a few dozen, and LAPACK's banded Cholesky (``dpbtrf``)
factorises them in tens of microseconds, several times faster than SuperLU. A
:class:`BandedPattern` is built once per sparsity pattern; each new set of values is then a
``bincount`` into the band and one factorisation.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from grammar_evo.linalg.ordering import adjacency, reverse_cuthill_mckee


class BandedPattern:
    """The RCM band layout of a symmetric sparsity pattern.

    Parameters
    ----------
    n : int
        Matrix size.
    rows, cols : ndarray of int
        Positions of the entries that will be given values (duplicates are summed); the
        pattern must be symmetric, and the values given to :meth:`factorise` too.
    order : ndarray of int, optional
        Elimination order (a permutation of ``range(n)``); by default the reverse
        Cuthill–McKee order of the pattern.
    """

    def __init__(self, n: int, rows: np.ndarray, cols: np.ndarray,
                 order: np.ndarray | None = None):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        if order is None:
            order = rcm_order(n, rows, cols)
        order = np.asarray(order, dtype=np.int64)
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n)
        pr, pc = rank[rows], rank[cols]
        upper = pr <= pc
        self.n = n
        self.order = order
        self.bandwidth = int(np.max(pc[upper] - pr[upper], initial=0))
        self._upper = np.flatnonzero(upper)
        self._slot = (self.bandwidth + pr[upper] - pc[upper]) * n + pc[upper]

    def factorise(self, values: np.ndarray) -> np.ndarray:
        """Return the banded Cholesky factor of the matrix with ``values`` at the pattern.

        Raises
        ------
        numpy.linalg.LinAlgError
            If the matrix is not positive definite (the message gives the failing row in
            the original numbering).
        """
        n, w = self.n, self.bandwidth
        band = np.bincount(self._slot, weights=np.asarray(values)[self._upper],
                           minlength=(w + 1) * n).reshape(w + 1, n)
        factor, info = dpbtrf(band, lower=0, overwrite_ab=1)
        if info != 0:
            row = int(self.order[info - 1]) if info > 0 else -1
            raise np.linalg.LinAlgError(f"matrix is not positive definite (row {row})")
        return factor

    def solve(self, factor: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve with a factor from :meth:`factorise`; ``rhs`` is (n,) or (n, k)."""
        x, info = dpbtrs(factor, np.asarray(rhs, dtype=float)[self.order], lower=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"banded solve failed (LAPACK info {info})")
        out = np.empty_like(x)
        out[self.order] = x
        return out


def rcm_order(n: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Reverse Cuthill–McKee order (from pseudo-peripheral nodes) of the graph with edges
    ``(rows[i], cols[i])``; diagonal entries are ignored."""
    edges = np.column_stack([rows, cols])
    return reverse_cuthill_mckee(adjacency(n, edges[edges[:, 0] != edges[:, 1]]))


def zigzag_order(n: int) -> np.ndarray:
    """The order ``0, 1, n-1, 2, n-2, ...``: a band of 2 for a path or a cycle numbered
    along itself (and of 2k for links k steps apart)."""
    order = np.empty(n, dtype=np.int64)
    order[0::2] = np.concatenate([[0], np.arange(n - 1, 0, -1)])[: (n + 1) // 2]
    order[1::2] = np.arange(1, n // 2 + 1)
    return order
