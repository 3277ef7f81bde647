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

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs, dtbtrs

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
        self.inv_corners = 1.0 / mesh.corner_count
        self.pair_a, self.pair_b, self.pair_face = corner_pairs(mesh)
        self.free = np.flatnonzero(~mesh.boundary_mask)
        self.sliding = np.asarray(sliding, dtype=np.int64)
        free_index = np.full(n, -1, dtype=np.int64)
        free_index[self.free] = np.arange(self.free.size)
        slide_index = np.full(n, -1, dtype=np.int64)
        slide_index[self.sliding] = np.arange(self.sliding.size)
        a, b = self.pair_a, self.pair_b
        # Laplacian entries (v, w) with value ±weight of their pair
        va, vb = np.concatenate([a, b, a, b]), np.concatenate([a, b, b, a])
        self._sign = np.repeat([1.0, 1.0, -1.0, -1.0], a.size)
        self._pair = np.tile(np.arange(a.size), 4)
        ff = np.flatnonzero((free_index[va] >= 0) & (free_index[vb] >= 0))
        self._ff = ff
        order = mesh.vertex_order
        order = free_index[order[free_index[order] >= 0]]
        self.pattern = BandedPattern(
            self.free.size, free_index[va[ff]], free_index[vb[ff]], order=order
        )
        ss = np.flatnonzero((slide_index[va] >= 0) & (slide_index[vb] >= 0))
        self._ss = ss
        self._ss_a, self._ss_b = slide_index[va[ss]], slide_index[vb[ss]]
        ns = self.sliding.size
        # the coupling of free and sliding vertices and the sliding block, as dense tables
        fs = np.flatnonzero((free_index[va] >= 0) & (slide_index[vb] >= 0))
        self._fs = fs
        self._fs_slot = free_index[va[fs]] * ns + slide_index[vb[fs]]
        self._ss_slot = self._ss_a * ns + self._ss_b
        # the corners as rows (4, F); a triangle's padding corner weighs nothing
        self._corners = np.ascontiguousarray(mesh.faces.T)
        self._corner_index = self._corners.reshape(-1)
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
        the corner pairs of ``E`` (a third as many terms); areas and gradient share the
        gathered corner coordinates.
        """
        cols = [points[:, k][self._corners] for k in range(points.shape[1])]  # (4, F) each
        d1 = [c[2] - c[0] for c in cols]
        d2 = [c[3] - c[1] for c in cols]
        if len(cols) == 2:
            area = 0.5 * np.abs(d1[0] * d2[1] - d1[1] * d2[0])
        else:
            ax = d1[1] * d2[2] - d1[2] * d2[1]
            ay = d1[2] * d2[0] - d1[0] * d2[2]
            az = d1[0] * d2[1] - d1[1] * d2[0]
            area = 0.5 * np.sqrt(ax * ax + ay * ay + az * az)
        area = np.maximum(area, 1e-12 * area.mean())
        quad = self._quad
        grad = []
        for c in cols:
            last = c[3] * quad
            centre = (c[0] + c[1] + c[2] + last) * self.inv_corners
            part = np.empty_like(c)
            np.subtract(c[:3], centre, out=part[:3])
            part[3] = last - centre * quad
            part *= area
            grad.append(np.bincount(self._corner_index, part.reshape(-1), self.n))
        out = np.column_stack(grad[:2])
        if slopes is not None:
            out += slopes * grad[2][:, None]
        return area, out

    def interior_factor(self, weights: np.ndarray):
        """The Cholesky factor of the interior equations with ``weights`` (None if there is
        no free vertex)."""
        if self.free.size == 0:
            return None
        return self.pattern.factorise((self._sign * weights[self._pair])[self._ff])

    def coupled_factor(self, weights: np.ndarray, tangents: np.ndarray, interior):
        """The factors of the joint equations of the free vertices and the sliding vertices'
        arc-length shifts with ``weights`` and the curve's ``tangents`` (ns, 2) (the curve
        replaced by its tangents); ``interior`` is :meth:`interior_factor` of the same
        weights. None if no vertex slides.

        The sliding block is eliminated through its dense Schur complement, so that a shift
        of the boundary carries the interior with it in one step (solving the two blocks in
        turn leaves the pattern sliding round the curve as a whole a slow mode).
        """
        nf, ns = self.free.size, self.sliding.size
        if ns == 0:
            return None
        if nf and interior.n_border:
            raise ValueError("coupled_step solves with the band alone: the interior has a border")
        value = self._sign * weights[self._pair]
        coupling = np.bincount(self._fs_slot, value[self._fs], nf * ns).reshape(nf, ns)
        schur = np.bincount(self._ss_slot, value[self._ss], ns * ns).reshape(ns, ns)
        half = interior.half_solve(coupling) if nf else coupling
        schur -= half.T @ half
        schur *= tangents @ tangents.T
        # a loop that nothing pins may turn as a whole: keep that mode determined
        schur.flat[:: ns + 1] += 1e-10 * np.abs(schur.diagonal()).max(initial=0.0)
        # LAPACK directly: scipy's checking wrappers cost as much as the factorisation here
        factor, info = dpotrf(schur, lower=0, clean=0, overwrite_a=1)
        if info:
            raise np.linalg.LinAlgError(
                f"the sliding block is not positive definite (leading minor {info})"
            )
        return half, factor

    def coupled_step(
        self, gradient: np.ndarray, tangents: np.ndarray, interior, coupled
    ) -> tuple[np.ndarray, np.ndarray]:
        """Moves (nf, 2) of the free vertices and shifts (ns,) of the sliding ones that zero
        the plan ``gradient`` (n, 2) of the joint equations (see :meth:`coupled_factor`)."""
        if coupled is None or not self.free.size:
            rhs = -np.take(gradient, self.free, 0)
            if coupled is None:
                return (interior.solve(rhs) if self.free.size else rhs), np.zeros(0)
            return rhs, self._shift(gradient, tangents, coupled[1], 0.0)
        half, schur = coupled
        # with A = RᵀR, the coupling enters as R⁻ᵀ L_fs (``half``): one solve split in two.
        # The interior pattern has no border (see __init__), so both halves are one LAPACK
        # banded solve each, the Jacobi scaling and the elimination order folded into one
        # gather (BandedCholesky's general solves cost as much again here)
        order, scale = interior.order, interior.scale[interior.order, None]
        rhs = gradient[self.free[order]]
        rhs *= -scale
        forward, _ = dtbtrs(interior.factor, rhs, uplo="U", trans="T", overwrite_b=1)
        shift = self._shift(gradient, tangents, schur, half.T @ forward)
        back, _ = dtbtrs(
            interior.factor, forward - half @ (shift[:, None] * tangents), uplo="U", overwrite_b=1
        )
        move = np.empty_like(back)
        move[order] = back * scale
        return move, shift

    def _shift(self, gradient, tangents, schur, pull) -> np.ndarray:
        """The sliding vertices' shifts from the Schur complement's factor ``schur`` and the
        interior's pull on them (half-solved, ``half.T @ forward``; 0 without free vertices)."""
        along = np.einsum("ij,ij->i", np.take(gradient, self.sliding, 0) + pull, tangents)
        shift, _ = dpotrs(schur, -along, lower=0)
        return shift
