"""Compiled loops of the linear algebra layer (numba): node-block assembly and orderings.

Each kernel takes C-contiguous float64 / int64 arrays. The assembly adds the entries in the
order the former ``bincount`` scatters did, so that its band is the same to the last bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def block_diagonal(matrices: np.ndarray, edges: np.ndarray, out: np.ndarray) -> None:
    """Add the diagonal of each element matrix (m, 2d, 2d) on node pairs ``edges`` (m, 2) to
    ``out`` (n d), node ``i``'s unknown ``r`` being ``d i + r``, element by element."""
    d = matrices.shape[1] // 2
    for e in range(matrices.shape[0]):
        for i in range(2 * d):
            out[d * edges[e, i // d] + i % d] += matrices[e, i, i]


@njit(cache=True)
def assemble_blocks(
    matrices: np.ndarray,
    edges: np.ndarray,
    scale: np.ndarray,
    position: np.ndarray,
    n_band_nodes: int,
    band: np.ndarray,
    coupling: np.ndarray,
    schur: np.ndarray,
) -> None:
    """Add the scaled element matrices ``s_i k_ij s_j`` (m, 2d, 2d) on node pairs ``edges``
    into the bordered band of the nodes at ``position`` (their places in elimination order).

    ``band`` (nb, w + 1) is the transpose of LAPACK's upper band storage, ``band[j, w + i − j]``
    for unknowns ``i <= j`` in elimination order; ``coupling`` (nb, nk) couples the band to the
    border, ``schur`` (nk, nk) is the border's block (upper triangle); ``scale`` is per unknown
    in the caller's numbering. The diagonal node blocks of all start nodes come first, then
    those of the end nodes, then the off-diagonal blocks, each held by the node eliminated
    first.
    """
    m, d = matrices.shape[0], matrices.shape[1] // 2
    w = band.shape[1] - 1
    nbn = n_band_nodes
    # each slot takes at most one entry of an element's block, so the loops within a block may
    # run column by column (contiguous in ``band``) without changing any slot's sum
    for end in range(2):
        for e in range(m):
            node = edges[e, end]
            base = d * position[node]
            start = d * end
            inside = position[node] < nbn
            for c in range(d):
                sc = scale[d * node + c]
                for r in range(c + 1):
                    value = matrices[e, start + r, start + c] * scale[d * node + r] * sc
                    if inside:
                        band[base + c, w + r - c] += value
                    else:
                        schur[base - d * nbn + r, base - d * nbn + c] += value
    for e in range(m):
        a, b = edges[e, 0], edges[e, 1]
        p, q = position[a], position[b]
        # the block's rows are the unknowns of the node eliminated first
        first, second, rows, cols = (a, b, 0, d) if p < q else (b, a, d, 0)
        lo, hi = min(p, q), max(p, q)
        for c in range(d):
            sc = scale[d * second + c]
            for r in range(d):
                value = matrices[e, rows + r, cols + c] * scale[d * first + r] * sc
                if hi < nbn:
                    band[d * hi + c, w + d * (lo - hi) + r - c] += value
                elif lo < nbn:
                    coupling[d * lo + r, d * (hi - nbn) + c] += value
                else:
                    schur[d * (lo - nbn) + r, d * (hi - nbn) + c] += value
