"""Compiled per-element loops of the frame solver (numba).

The element arrays are small (a thousand bars) and the numpy forms of these loops were chains
of batched 12 × 12 matmuls, temporaries and ``bincount`` scatters, whose per-call overhead and
dense zero blocks cost more than the arithmetic. Each kernel takes C-contiguous float64 /
int64 arrays and writes into an output it is given.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def rotate_blocks(k_local: np.ndarray, rotation: np.ndarray, out: np.ndarray) -> None:
    """Write ``Tᵀ k T`` with ``T = diag(R, R, R, R)`` for each element into ``out`` (m, 12, 12).

    Only the 3 × 3 blocks are multiplied: ``Rᵀ k_ab R`` for each of the 16 blocks ``k_ab``,
    where the dense 12 × 12 products spent three quarters of their work on zero blocks of T.
    """
    tmp = np.empty((3, 3))
    for e in range(k_local.shape[0]):
        r = rotation[e]
        k = k_local[e]
        for a in range(0, 12, 3):
            for b in range(0, 12, 3):
                for p in range(3):
                    for j in range(3):
                        tmp[p, j] = (k[a + p, b] * r[0, j] + k[a + p, b + 1] * r[1, j]) + k[
                            a + p, b + 2
                        ] * r[2, j]
                for i in range(3):
                    for j in range(3):
                        out[e, a + i, b + j] = (r[0, i] * tmp[0, j] + r[1, i] * tmp[1, j]) + r[
                            2, i
                        ] * tmp[2, j]


@njit(cache=True)
def _beam_product(c: np.ndarray, x: np.ndarray, f: np.ndarray) -> None:
    """``f = k x`` for the local beam matrix ``k`` of the ten terms ``c`` (the pattern of
    :func:`grammar_evo.mechanics.elements.element_matrices`), local vectors of 12."""
    a, t, z12, z6, z4, z2, y12, y6, y4, y2 = (
        c[0],
        c[1],
        c[2],
        c[3],
        c[4],
        c[5],
        c[6],
        c[7],
        c[8],
        c[9],
    )
    f[0] = a * (x[0] - x[6])
    f[6] = -f[0]
    f[3] = t * (x[3] - x[9])
    f[9] = -f[3]
    shear_y = x[1] - x[7]
    f[1] = z12 * shear_y + z6 * (x[5] + x[11])
    f[7] = -f[1]
    f[5] = z6 * shear_y + z4 * x[5] + z2 * x[11]
    f[11] = z6 * shear_y + z2 * x[5] + z4 * x[11]
    shear_z = x[2] - x[8]
    f[2] = y12 * shear_z - y6 * (x[4] + x[10])
    f[8] = -f[2]
    f[4] = -y6 * shear_z + y4 * x[4] + y2 * x[10]
    f[10] = -y6 * shear_z + y2 * x[4] + y4 * x[10]


@njit(cache=True)
def element_products(
    slots: np.ndarray,
    rotation: np.ndarray,
    elastic_terms: np.ndarray,
    geometric_terms: np.ndarray,
    forces: np.ndarray,
    local: np.ndarray,
    elastic: bool,
    geometric: bool,
    out: np.ndarray,
) -> None:
    """Add ``Σ_e Pₑᵀ Tₑᵀ (kₑ + Nₑ gₑ) Tₑ xₑ`` to ``out`` (n_slots, c) for element vectors
    ``local`` (m, 12, c) in global axes, axial forces ``forces`` (m, c) and element DOF rows
    ``slots`` (m, 12).

    ``kₑ`` and ``gₑ`` are the local elastic and geometric (per unit force) matrices of the
    terms (m, 10), ``Tₑ = diag(R, R, R, R)`` of the rotations (m, 3, 3); ``elastic`` and
    ``geometric`` say which of the two count. Products in local axes read 34 numbers per
    element instead of two 12 × 12 matrices, whose memory traffic bounded the former products.
    """
    m, d, n_cols = local.shape
    terms = np.empty(10)
    x = np.empty(12)
    f = np.empty(12)
    for e in range(m):
        r = rotation[e]
        for col in range(n_cols):
            for t in range(10):
                value = 0.0
                if elastic:
                    value = elastic_terms[e, t]
                if geometric:
                    value += forces[e, col] * geometric_terms[e, t]
                terms[t] = value
            for b in range(0, 12, 3):
                for i in range(3):
                    x[b + i] = (r[i, 0] * local[e, b, col] + r[i, 1] * local[e, b + 1, col]) + r[
                        i, 2
                    ] * local[e, b + 2, col]
            _beam_product(terms, x, f)
            for b in range(0, 12, 3):
                for j in range(3):
                    out[slots[e, b + j], col] += (r[0, j] * f[b] + r[1, j] * f[b + 1]) + r[
                        2, j
                    ] * f[b + 2]


@njit(cache=True)
def bar_forces(
    axial: np.ndarray, rigidity: np.ndarray, local: np.ndarray, geometric: bool, out: np.ndarray
) -> None:
    """Write the axial forces ``N = Σ_i axial[e, i] local[e, i, c]``, or with ``geometric``
    ``N / (1 − N / EA)``, into ``out`` (m, c); ``rigidity`` is ``EA`` (m,)."""
    m, d, n_cols = local.shape
    for e in range(m):
        for col in range(n_cols):
            force = 0.0
            for i in range(d):
                force += axial[e, i] * local[e, i, col]
            if geometric:
                force = force / (1.0 - force / rigidity[e])
            out[e, col] = force
