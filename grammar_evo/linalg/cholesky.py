"""Bordered banded Cholesky factorisation of sparse symmetric positive definite matrices.

The one factorisation of geometry (force densities, smoothing) and mechanics (frame
stiffness). The matrices are planar-graph Laplacians or frame stiffnesses of a few hundred
nodes: after a reverse Cuthill–McKee order their band is a few dozen, and LAPACK's banded
Cholesky (``dpbtrf``, the routine behind ``scipy.linalg.cholesky_banded``) factorises them
faster than SuperLU (``splu`` with ``MMD_AT_PLUS_A``, symmetric mode; on the 3444-DOF benchmark
gridshell, see ``analysis/benchmarks/bench_frame.py``). A :class:`BandedPattern` maps the
entries of a sparsity pattern to their band slots once; each set of values is then a
``bincount`` into the band and one factorisation. Scattering entries straight into the band
skips building and permuting a CSC matrix, which costs more than the scatter itself.
A frame's stiffness is laid out by its 6 × 6 node blocks instead, which is cheaper still
(:mod:`grammar_evo.linalg.node_blocks`); both end in the same factorisation.

A pole's fan makes one node adjacent to dozens: in a band it would double the bandwidth (40
against 21 nodes on the centre-pole pillow), so such hubs form a dense border eliminated last
(see :func:`grammar_evo.linalg.ordering.bordered_order`). Cutting the band into segments of
their own bandwidth was tried and dropped: each junction's dense coupling block costs as much
as ``2b`` rows of band, which ate the saving on these 3000-DOF frames. So was a compiled
(numba) envelope Cholesky, which skips the zeros above each column's first entry (59 % of the
band of the corner-pole pillow): without fastmath its loops ran 1.5–4× slower than
``dpbtrf``'s BLAS kernels, so LAPACK factorises.

A singular matrix shows up as a pivot that is zero up to rounding, and rounding can leave it
slightly positive, which LAPACK accepts: hence :data:`PIVOT_TOL`. The solvers check the
structure first (:func:`grammar_evo.linalg.connectivity.unheld_part`); the tolerance is the
second line, for singular systems that no graph shows (a frame free to spin about a line).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs, dpotrf, dtbtrs, dtrtrs

from grammar_evo.linalg.ordering import rcm_order

PIVOT_TOL = 1e-12
"""Smallest admissible Cholesky pivot relative to the largest diagonal entry, which is 1 once
the matrix is scaled to a unit diagonal.

A stable frame's scaled pivots are bounded below by the smallest eigenvalue of the scaled
matrix (around 1e-7 for a cantilever of 100 elements); a rigid-body mode, or the constant
vector of a Laplacian, leaves a rounding-level pivot (around 1e-16).
"""


class SingularMatrixError(np.linalg.LinAlgError):
    """The matrix is not positive definite (within ``PIVOT_TOL``) at unknown ``index``."""

    def __init__(self, message: str, index: int):
        super().__init__(message)
        self.index = index


@dataclass(frozen=True, eq=False)
class BandedCholesky:
    """``S A S = Pᵀ Rᵀ R P`` with a bordered-band Cholesky factor ``R = [[U, W], [0, V]]``.

    ``S`` is the Jacobi scaling and ``P`` the elimination order. The first unknowns form a
    band factorised by LAPACK (``U``); the last ``n_border`` ones (e.g. the DOFs of hub nodes,
    see :func:`grammar_evo.linalg.ordering.bordered_order`) form a dense border: ``W = U⁻ᵀ C``
    couples them to the band and ``V`` factorises their Schur complement ``D − WᵀW``.

    Attributes
    ----------
    order : ndarray of int, shape (n,)
        ``order[i]`` is the unknown eliminated in position ``i``.
    scale : ndarray, shape (n,)
        ``1/sqrt(diag A)`` per unknown; it makes the pivot test independent of units.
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

    @cached_property
    def _scale_in_order(self) -> np.ndarray:
        # (scale * rhs)[order] as rhs[order] * scale[order]: the same products, one gather less
        return self.scale[self.order][:, None]

    def half_solve(self, rhs: np.ndarray, groups: int = 8) -> np.ndarray:
        """Return ``Z = R⁻ᵀ P S rhs`` for a block (n, k), so that ``ZᵀZ = rhsᵀ A⁻¹ rhs``: the
        Schur complement of a coupling block at half the cost of :meth:`solve`.

        A column whose leading entries (in elimination order) are zero keeps them zero, so
        the columns are solved in up to ``groups`` batches by where their first non-zero
        falls, each batch over the trailing rows only: a sparse coupling block, whose columns
        start all along the band, costs about half as much.
        """
        scaled = np.asarray(rhs, dtype=float)[self.order] * self._scale_in_order
        nb = self.factor.shape[1]
        z = scaled[:nb]
        if nb and z.shape[1] and (z[0] != 0).all():
            # every column starts at the top (a dense right-hand side): one solve, unbatched
            z, _ = dtbtrs(self.factor, z, uplo="U", trans="T")
        elif nb and z.shape[1] == 1:
            # (one column is one batch: no sort)
            nonzero = np.flatnonzero(z[:, 0])
            z = np.zeros_like(z)
            if nonzero.size:
                start = int(nonzero[0])
                z[start:], _ = dtbtrs(
                    self.factor[:, start:], scaled[start:nb], uplo="U", trans="T", overwrite_b=1
                )
        elif nb and z.shape[1]:
            nonzero = z != 0
            first = np.where(nonzero.any(axis=0), nonzero.argmax(axis=0), nb)
            by_start = np.argsort(first, kind="stable")
            z = np.zeros_like(z)
            for batch in np.array_split(by_start, min(groups, by_start.size)):
                start = int(first[batch[0]])
                if start < nb:
                    z[start:, batch], _ = dtbtrs(
                        self.factor[:, start:],
                        scaled[start:nb, batch],
                        uplo="U",
                        trans="T",
                        overwrite_b=1,
                    )
        if self.n_border == 0:
            return z
        tail, _ = dtrtrs(self.border, scaled[nb:] - self.coupling.T @ z, trans=1, overwrite_b=1)
        return np.vstack([z, tail])

    def back_solve(self, half: np.ndarray) -> np.ndarray:
        """Return ``x = S Pᵀ R⁻¹ half`` for a block (n, k): the solution of ``A x = rhs`` for
        ``half = half_solve(rhs)``, so that one solve may be split around a change of the
        right-hand side made in the half-solved space."""
        half = np.asarray(half, dtype=float)
        nb = self.factor.shape[1]
        head, tail = half[:nb], half[nb:]
        if self.n_border:
            tail, _ = dtrtrs(self.border, tail, overwrite_b=0)
            head = head - self.coupling @ tail
        if nb:
            head, _ = dtbtrs(self.factor, head, uplo="U", overwrite_b=0)
        y = np.vstack([head, tail]) if self.n_border else head
        x = np.empty_like(y)
        x[self.order] = y
        return self.scale[:, None] * x

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Return the solution of ``A x = rhs`` for a vector (n,) or a block (n, k)."""
        rhs = np.asarray(rhs, dtype=float)
        block = rhs.reshape(rhs.shape[0], -1)
        scaled = block[self.order] * self._scale_in_order
        if self.n_border == 0:
            y, _ = dpbtrs(self.factor, scaled, lower=0, overwrite_b=1)
        else:
            nb = self.factor.shape[1]
            # an all-border matrix skips the band: LAPACK returns an empty solution with zero
            # strides, which numpy's matmul misreads (it gave inf)
            z = head = scaled[:nb]
            if nb:
                z, _ = dtbtrs(self.factor, z, uplo="U", trans="T", overwrite_b=1)
            tail, _ = dtrtrs(self.border, scaled[nb:] - self.coupling.T @ z, trans=1, overwrite_b=1)
            tail, _ = dtrtrs(self.border, tail, overwrite_b=1)
            if nb:
                head, _ = dtbtrs(self.factor, z - self.coupling @ tail, uplo="U", overwrite_b=1)
            y = np.vstack([head, tail])
        x = np.empty_like(y)
        x[self.order] = y
        return (self.scale[:, None] * x).reshape(rhs.shape)


def _check_pivots(pivots: np.ndarray, order: np.ndarray) -> None:
    # NaN fails the test too
    if not (pivots >= PIVOT_TOL).all():
        small = np.flatnonzero(~(pivots >= PIVOT_TOL))[0]
        raise SingularMatrixError(
            f"scaled pivot {pivots[small]:.3g} below {PIVOT_TOL:g}", int(order[small])
        )


class BandedPattern:
    """The bordered-band layout of a symmetric sparsity pattern in an elimination order.

    Parameters
    ----------
    n : int
        Matrix size.
    rows, cols : ndarray of int
        Positions of the entries that will be given values (duplicates are summed). The
        pattern must be symmetric, and so must the values given to :meth:`factorise`: of each
        off-diagonal pair only the entry in the upper triangle (in elimination order) is read.
    order : ndarray of int, optional
        Elimination order (a permutation of ``range(n)``); by default the reverse
        Cuthill–McKee order of the pattern.
    n_border : int
        How many of the last unknowns of ``order`` form the dense border.
    """

    def __init__(
        self,
        n: int,
        rows: np.ndarray,
        cols: np.ndarray,
        order: np.ndarray | None = None,
        n_border: int = 0,
    ):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        order = rcm_order(n, rows, cols) if order is None else np.asarray(order, np.int64)
        position = np.empty(n, dtype=np.int64)
        position[order] = np.arange(n)
        a, b = position[rows], position[cols]
        take = np.flatnonzero(a <= b)
        # a pattern given in its upper triangle only (None) reads every value as it comes
        self._lay_out(
            order, n_border, None if take.size == a.size else take, a[take], b[take], None
        )

    @classmethod
    def from_elements(
        cls, unknowns: np.ndarray, order: np.ndarray, n_border: int = 0
    ) -> BandedPattern:
        """Return the pattern of ``Σ_e Pₑᵀ kₑ Pₑ`` for element matrices ``kₑ`` (d, d) on the
        unknowns ``unknowns[e]`` (−1 for an eliminated DOF); :meth:`factorise` then takes the
        element matrices' upper triangles, ``matrices[:, i, j]`` for ``(i, j)`` of
        ``numpy.triu_indices(d)``."""
        order = np.asarray(order, dtype=np.int64)
        n = order.size
        position = np.empty(n, dtype=np.int64)
        position[order] = np.arange(n)
        slot = np.where(unknowns >= 0, position[unknowns], -1)
        i, j = np.triu_indices(slot.shape[1])
        a, b = slot[:, i], slot[:, j]
        keep = (a >= 0) & (b >= 0)
        # an off-diagonal pair on one unknown stands for both (i, j) and (j, i)
        twice = ((a == b) & (i != j))[keep]
        weight = np.where(twice, 2.0, 1.0) if twice.any() else None
        a, b = a[keep], b[keep]
        pattern = cls.__new__(cls)
        pattern._lay_out(
            order, n_border, np.flatnonzero(keep), np.minimum(a, b), np.maximum(a, b), weight
        )
        return pattern

    def _lay_out(
        self,
        order: np.ndarray,
        n_border: int,
        take: np.ndarray | None,
        rows: np.ndarray,
        cols: np.ndarray,
        weight: np.ndarray | None,
    ) -> None:
        # rows <= cols are positions in elimination order, the upper triangle of P A Pᵀ
        n = order.size
        nb = n - n_border
        order = order.copy()
        order.setflags(write=False)
        self.n, self.order, self.n_border = n, order, n_border
        self._take, self._weight, self._rows, self._cols = take, weight, rows, cols
        on_diagonal = rows == cols
        self._diagonal = np.flatnonzero(on_diagonal)
        self._diagonal_row = rows[on_diagonal]
        # LAPACK upper band storage ab[w + i - j, j] = a[i, j], built as its Fortran-ordered
        # transpose so dpbtrf can factorise in place without a copy
        if n_border == 0:
            # (the common case: no pass over the entries for the border's empty blocks)
            self.bandwidth = w = int(np.max(cols - rows, initial=0))
            self._band = None
            self._band_slot = cols * (w + 1) + (w + rows - cols)
            return
        in_band = cols < nb
        self.bandwidth = w = int(np.max(cols[in_band] - rows[in_band], initial=0))
        self._band = np.flatnonzero(in_band)
        self._band_slot = (cols * (w + 1) + (w + rows - cols))[in_band]
        to_border = ~in_band & (rows < nb)
        self._coupling = np.flatnonzero(to_border)
        self._coupling_slot = rows[to_border] * n_border + cols[to_border] - nb
        within = rows >= nb
        self._schur = np.flatnonzero(within)
        self._schur_slot = (rows[within] - nb) * n_border + cols[within] - nb

    def factorise(self, values: np.ndarray) -> BandedCholesky:
        """Return the Cholesky factorisation of the matrix with ``values`` at the pattern.

        Raises
        ------
        SingularMatrixError
            If a diagonal entry is not positive, LAPACK finds the matrix not positive definite
            or a pivot of the unit-diagonal scaled matrix is below ``PIVOT_TOL``; its
            ``index`` is the unknown (in the caller's numbering) where that happened.
        """
        n, nb, w, order = self.n, self.n - self.n_border, self.bandwidth, self.order
        values = np.asarray(values, dtype=float).reshape(-1)
        if self._take is not None:
            values = values[self._take]
        if self._weight is not None:
            values = values * self._weight
        diag = np.bincount(self._diagonal_row, values[self._diagonal], minlength=n)
        if not (diag > 0).all():
            bad = np.flatnonzero(~(diag > 0))[0]
            raise SingularMatrixError(
                f"diagonal entry {diag[bad]:.3g} is not positive", int(order[bad])
            )
        scale = 1.0 / np.sqrt(diag)
        values = values * scale[self._rows] * scale[self._cols]
        band = values if self._band is None else values[self._band]
        band = np.bincount(self._band_slot, band, minlength=nb * (w + 1)).reshape(nb, w + 1).T
        nk = self.n_border
        coupling = schur = None
        if nk:
            coupling = np.bincount(
                self._coupling_slot, values[self._coupling], minlength=nb * nk
            ).reshape(nb, nk)
            schur = np.bincount(self._schur_slot, values[self._schur], minlength=nk * nk)
        return _factorise_bordered(band, coupling, schur, scale, order)


def _factorise_bordered(
    band: np.ndarray,
    coupling: np.ndarray | None,
    schur: np.ndarray | None,
    scale: np.ndarray,
    order: np.ndarray,
) -> BandedCholesky:
    """Factorise the scaled matrix held as its band (Fortran-ordered LAPACK upper storage,
    overwritten), its band-to-border block (nb, nk) and the upper triangle of its border
    block (nk * nk, flat); ``None`` for both blocks without a border. ``scale`` is per
    position in ``order``."""
    w, nb = band.shape[0] - 1, band.shape[1]
    factor, info = dpbtrf(band, lower=0, overwrite_ab=1)
    if info > 0:
        # LAPACK reports the (1-based) leading minor that is not positive definite
        raise SingularMatrixError("matrix is not positive definite", int(order[info - 1]))
    _check_pivots(factor[w] ** 2, order)
    nk = 0 if coupling is None else coupling.shape[1]
    border = np.zeros((nk, nk))
    if nk:
        if nb:
            coupling, _ = dtbtrs(factor, coupling, uplo="U", trans="T", overwrite_b=1)
        # dpotrf reads the upper triangle only, which is all the entries hold
        schur = schur.reshape(nk, nk) - coupling.T @ coupling
        border, info = dpotrf(schur, lower=0, clean=1, overwrite_a=1)
        if info > 0:
            raise SingularMatrixError("matrix is not positive definite", int(order[nb + info - 1]))
        _check_pivots(np.diag(border) ** 2, order[nb:])
    else:
        coupling = np.zeros((nb, 0))
    unknown_scale = np.empty(order.size)
    unknown_scale[order] = scale
    for array in (unknown_scale, factor, coupling, border):
        array.setflags(write=False)
    return BandedCholesky(
        order=order, scale=unknown_scale, factor=factor, coupling=coupling, border=border
    )


def factorise_elements(
    matrices: np.ndarray, unknowns: np.ndarray, order: np.ndarray, n_border: int = 0
) -> BandedCholesky:
    """Assemble and factorise ``A = Σ_e Pₑᵀ kₑ Pₑ`` in bordered-band form.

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
        As :meth:`BandedPattern.factorise`.
    """
    i, j = np.triu_indices(matrices.shape[1])
    return BandedPattern.from_elements(unknowns, order, n_border).factorise(matrices[:, i, j])
