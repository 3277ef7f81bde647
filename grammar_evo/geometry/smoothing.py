"""The area-weighted smoothing equations of a dense mesh, solved jointly over the interior and
the sliding boundary.

Area-weighted Laplacian smoothing moves a vertex to ``Σ_f A_f c_f / Σ_f A_f`` over its faces
(areas ``A_f``, vertex centroids ``c_f``). Since ``Σ_f A_f (x_v - c_f) = ∂E/∂x_v`` for

    E(x) = Σ_f (A_f / k_f) Σ_{v<w in f} |x_v - x_w|² / 2      (k_f corners of face f),

the smoothing's fixed point, with the areas frozen, is the minimiser of the quadratic ``E``:
for a free vertex ``∂E/∂x_v = 0``, for a vertex sliding on a curve with tangent ``t``
``t · ∂E/∂x_v = 0``. :class:`SmoothingSystem` gives the minimiser over the free vertices and
the sliding vertices' arc-length shifts at once, the curve replaced by its tangents: the
free block by a banded Cholesky factor (x and y sharing it), the sliding block through its
dense Schur complement (a few dozen unknowns). Solving the two blocks in turn instead (the
interior with the boundary held, then the boundary with the interior held) leaves a slow mode,
the pattern sliding round the curve as a whole, which the interior resists in each half-step
though the energy barely changes along it.

On a height field ``z(x, y)`` (a surface patch) the points are ``X = (x, y, z(x, y))``, the
areas are 3D and ``E`` sums 3D distances; its gradient in the plan coordinates is, by the
chain rule, ``∂E/∂x_v + ∂z/∂x (v) ∂E/∂z_v``: zero exactly where the move to the 3D
area-weighted mean of the face centroids is normal to the surface, the fixed point of
smoothing on the surface with each vertex projected back to its closest surface point. The
steps then solve with the plan matrix (the height term is a quasi-Newton right-hand side).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpotrf

from grammar_evo.geometry import _relax_kernels as kernels
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.linalg.cholesky import BandedPattern

PAIRS = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)])
TRIANGLE_PAIRS = np.array([True, True, False, True, False, False])
"""Corner pairs of a quad; of a triangle ``(a, b, c, c)`` only ``ab``, ``bc`` and ``ca``."""


def corner_pairs(mesh: DenseMesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(a, b, face)``: the two vertices and the face of every corner pair of every
    face (a quad has six, its edges and diagonals; a triangle three)."""
    keep = np.where(mesh.is_triangle[:, None], TRIANGLE_PAIRS, True)
    face = np.broadcast_to(np.arange(mesh.n_faces)[:, None], keep.shape)[keep]
    return mesh.faces[:, PAIRS[:, 0]][keep], mesh.faces[:, PAIRS[:, 1]][keep], face


class SmoothingSystem:
    """The smoothing equations of ``mesh`` with the boundary vertices ``sliding`` on a curve
    and every other boundary vertex fixed.

    Raises
    ------
    numpy.linalg.LinAlgError
        From :meth:`interior_factor` or :meth:`coupled_factor` when the equations are
        singular (a free vertex whose faces all have zero area).
    """

    def __init__(self, mesh: DenseMesh, sliding: np.ndarray):
        n = mesh.n_vertices
        self.n = n
        self.faces = mesh.faces
        self.inv_corners = np.ascontiguousarray(1.0 / mesh.corner_count, dtype=float)
        self.pair_a, self.pair_b, self.pair_face = corner_pairs(mesh)
        self.free = np.flatnonzero(~mesh.boundary_mask)
        self.sliding = np.asarray(sliding, dtype=np.int64)
        free_index = np.full(n, -1, dtype=np.int64)
        free_index[self.free] = np.arange(self.free.size)
        slide_index = np.full(n, -1, dtype=np.int64)
        slide_index[self.sliding] = np.arange(self.sliding.size)
        # the Laplacian's entries of each block: the pair and sign giving each its value, and
        # its place in the block
        blocks = ((free_index, free_index), (slide_index, slide_index), (free_index, slide_index))
        a, b = (np.ascontiguousarray(p, dtype=np.int64) for p in (self.pair_a, self.pair_b))
        entries = [kernels.laplacian_entries(a, b, rows, cols) for rows, cols in blocks]
        (self._ff, ff), (self._ss, ss), (self._fs, fs) = ((e[:2], e[2:]) for e in entries)
        order = mesh.vertex_order
        order = free_index[order[free_index[order] >= 0]]
        self.pattern = BandedPattern(self.free.size, *ff, order=order)
        self._ss_a, self._ss_b = ss
        self._fs_rows, self._fs_cols = fs
        # the corners as rows (4, F); a triangle's padding corner weighs nothing
        self._corners = np.ascontiguousarray(mesh.faces.T, dtype=np.int64)
        self._quad = (~mesh.is_triangle).astype(float)

    def weights(self, points: np.ndarray) -> np.ndarray:
        """Pair weights ``A_f / k_f`` of points (n, 2) (plan areas) or (n, 3) (3D areas), the
        areas floored as in :meth:`areas_and_gradient`."""
        return self.pair_weights(self.areas_and_gradient(points)[0])

    def pair_weights(self, areas: np.ndarray) -> np.ndarray:
        """Pair weights ``A_f / k_f`` of the face ``areas`` (F,)."""
        return (areas * self.inv_corners)[self.pair_face]

    def areas_and_gradient(
        self, points: np.ndarray, slopes: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the face areas (F,) of points (n, 2) or (n, 3), floored to keep zero-area
        faces from decoupling, and ``∂E/∂(x, y)`` (n, 2) with those areas frozen; on a height
        field (points (n, 3)) with ``slopes`` (n, 2) ``(∂z/∂x, ∂z/∂y)``, by the chain rule.

        The gradient is summed by corners, ``Σ_f A_f (x_v - c_f)``, which equals the sum over
        the corner pairs of ``E`` (a third as many terms), in one compiled pass over the faces.
        """
        area = np.empty(self.faces.shape[0])
        gradient = np.empty((self.n, 2))
        kernels.areas_and_gradient(
            np.ascontiguousarray(points, dtype=float),
            self._corners,
            self.inv_corners,
            self._quad,
            _NO_SLOPES if slopes is None else np.ascontiguousarray(slopes, dtype=float),
            area,
            gradient,
        )
        return area, gradient

    def interior_factor(self, weights: np.ndarray):
        """The Cholesky factor of the interior equations with ``weights`` (None if there is
        no free vertex)."""
        if self.free.size == 0:
            return None
        return self.pattern.factorise(_entries(weights, self._ff))

    def coupled_factor(self, weights: np.ndarray, tangents: np.ndarray, interior) -> Coupled:
        """The factors of the joint equations of the free vertices and the sliding vertices'
        arc-length shifts with ``weights`` and the curve's ``tangents`` (ns, 2) (the curve
        replaced by its tangents); ``interior`` is :meth:`interior_factor` of the same
        weights.

        The sliding block is eliminated through its dense Schur complement, so that a shift
        of the boundary carries the interior with it in one step (solving the two blocks in
        turn leaves the pattern sliding round the curve a slow mode).

        Raises
        ------
        numpy.linalg.LinAlgError
            If the Schur complement is not positive definite.
        """
        if interior is not None and interior.n_border:
            raise ValueError("coupled_step solves with the band alone: the interior has a border")
        band, order, scale = _band(interior)
        tangents = np.ascontiguousarray(tangents, dtype=float)
        half, rank, first, active = kernels.coupling_half(
            band,
            order,
            scale,
            self._fs_rows,
            self._fs_cols,
            _entries(weights, self._fs),
            self.sliding.size,
        )
        schur = kernels.sliding_block(
            half.T @ half, rank, self._ss_a, self._ss_b, _entries(weights, self._ss), tangents
        )
        if schur.size:
            # LAPACK directly: scipy's checking wrappers cost as much as the factorisation here
            schur, info = dpotrf(schur, lower=1, clean=0, overwrite_a=1)
            if info:
                raise np.linalg.LinAlgError(
                    f"the sliding block is not positive definite (leading minor {info})"
                )
        # (dpotrf returns Fortran order; the kernels take C order, one signature)
        return Coupled(
            kernels.by_rows(band),
            (half, np.ascontiguousarray(half.T), rank, first, active, np.ascontiguousarray(schur)),
        )

    def coupled_step(
        self, gradient: np.ndarray, tangents: np.ndarray, interior, coupled: Coupled
    ) -> tuple[np.ndarray, np.ndarray]:
        """Moves (nf, 2) of the free vertices and shifts (ns,) of the sliding ones that zero
        the plan ``gradient`` (n, 2) of the joint equations (see :meth:`coupled_factor`).

        With ``A = RᵀR``, the coupling enters as ``R⁻ᵀ L_fs`` (the factor's ``half``): one
        interior solve split in two around the boundary shift, in one compiled pass.
        """
        band, order, scale = _band(interior)
        return kernels.coupled_step(
            np.ascontiguousarray(gradient, dtype=float),
            self.free,
            (band, coupled.rows),
            order,
            scale,
            coupled.coupling,
            self.sliding,
            np.ascontiguousarray(tangents, dtype=float),
        )


@dataclass(frozen=True, eq=False)
class Coupled:
    """The factors of the joint equations (:meth:`SmoothingSystem.coupled_factor`).

    Attributes
    ----------
    rows : ndarray, shape (nf, bandwidth + 1)
        The interior factor ``R`` row by row (see :func:`~grammar_evo.geometry.
        _relax_kernels.by_rows`).
    coupling : tuple of ndarray
        ``R⁻ᵀ L_fs`` (nf, ns) with rows in elimination order and columns sorted by their
        first non-zero, its transpose, the sorted rank of each sliding vertex, each sorted
        column's first non-zero row, the count of non-zero columns of each row, and the
        lower Cholesky factor of the sliding block's Schur complement in the sorted order
        (see :func:`~grammar_evo.geometry._relax_kernels.coupled_step`).
    """

    rows: np.ndarray
    coupling: tuple[np.ndarray, ...]


_NO_SLOPES = np.zeros((0, 2))
_NO_BAND = (np.zeros((0, 1)), np.zeros(0, dtype=np.int64), np.zeros(0))
for _empty in _NO_BAND:
    # read-only like a factor's arrays, so that the kernels see one signature
    _empty.setflags(write=False)


def _entries(weights: np.ndarray, entries: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The Laplacian's values ``±weight`` at ``entries``, the pair and sign of each."""
    pair, sign = entries
    return sign * weights[pair]


def _band(interior) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The interior factor as the kernels read it: ``(band, order, scale)`` (see
    :mod:`grammar_evo.geometry._relax_kernels`); empty without free vertices."""
    if interior is None:
        return _NO_BAND
    return interior.factor.T, interior.order, interior.scale
