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
def element_products(
    slots: np.ndarray,
    local: np.ndarray,
    k: np.ndarray,
    g: np.ndarray,
    forces: np.ndarray,
    elastic: bool,
    geometric: bool,
    out: np.ndarray,
) -> None:
    """Add ``Σ_e Pₑᵀ (kₑ + Nₑ gₑ) xₑ`` to ``out`` (n_slots, c) for element vectors ``local``
    (m, 12, c), axial forces ``forces`` (m, c) and element DOF rows ``slots`` (m, 12).

    ``elastic`` and ``geometric`` say which of the two terms count. The elements add their
    entries in the order of a ``bincount`` over ``slots.ravel()``.
    """
    m, d, c = local.shape
    for e in range(m):
        for i in range(d):
            row = slots[e, i]
            for col in range(c):
                total = 0.0
                if elastic:
                    for j in range(d):
                        total += k[e, i, j] * local[e, j, col]
                if geometric:
                    kg = 0.0
                    for j in range(d):
                        kg += g[e, i, j] * local[e, j, col]
                    total += forces[e, col] * kg
                out[row, col] += total
