"""Bordered banded Cholesky of a matrix made of node blocks, laid out block by block.

A frame's stiffness couples the ``d = 6`` DOFs of a node with each other and with those of its
neighbours: it is a matrix of ``d × d`` node blocks. Numbering the unknowns node by node, with
the fixed DOFs kept as unit rows, every element's entries land at band slots that are one
per-element offset plus a block position, instead of a position looked up for each of the
``78 m`` entries (:meth:`grammar_evo.linalg.cholesky.BandedPattern.from_elements`). The
assembly is a compiled loop over the elements (:mod:`grammar_evo.linalg._kernels`), which adds
the entries in the order of the ``bincount`` scatters it replaced (the same band, bit for bit):
0.55–0.8 ms instead of 1.75–2.2 ms on the pillow designs of ``bench_evaluators``.
The unit rows change neither the solution nor the factor of the free DOFs, since nothing
couples to them.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.linalg._kernels import assemble_blocks, block_diagonal
from grammar_evo.linalg.cholesky import BandedCholesky, SingularMatrixError, _factorise_bordered


def factorise_node_blocks(
    matrices: np.ndarray,
    edges: np.ndarray,
    node_order: np.ndarray,
    n_border_nodes: int,
    fixed: np.ndarray,
) -> BandedCholesky:
    """Assemble and factorise ``A = Σ_e Pₑᵀ kₑ Pₑ`` of element matrices on node pairs.

    Parameters
    ----------
    matrices : ndarray, shape (m, 2d, 2d)
        Symmetric element matrices: the ``d`` unknowns of the start node, then those of the end
        node (its upper triangle is read).
    edges : ndarray of int, shape (m, 2)
        Start and end node of each element, two different nodes.
    node_order : ndarray of int, shape (n,)
        Elimination order of the nodes; the last ``n_border_nodes`` form the dense border.
    n_border_nodes : int
    fixed : ndarray of bool, shape (n * d,)
        Eliminated unknowns (node ``i``'s are ``d i … d i + d − 1``): their rows and columns are
        dropped and replaced by unit rows, so the factor solves the free unknowns exactly and
        returns zero at the fixed ones.

    Returns
    -------
    BandedCholesky
        Over all ``n * d`` unknowns, node ``i``'s unknown ``r`` being ``d i + r``.

    Raises
    ------
    SingularMatrixError
        As :meth:`grammar_evo.linalg.cholesky.BandedPattern.factorise`, naming a free unknown.
    """
    matrices = np.ascontiguousarray(matrices, dtype=float)
    edges = np.ascontiguousarray(edges, dtype=np.int64)
    d = matrices.shape[1] // 2
    n = node_order.size
    nbn = n - n_border_nodes
    nb, nk = d * nbn, d * n_border_nodes
    position = np.empty(n, dtype=np.int64)
    position[node_order] = np.arange(n)
    diag = np.zeros(n * d)
    block_diagonal(matrices, edges, diag)
    free = ~fixed
    if not (diag[free] > 0).all():
        bad = np.flatnonzero(free & ~(diag > 0))[0]
        raise SingularMatrixError(f"diagonal entry {diag[bad]:.3g} is not positive", int(bad))
    # a fixed unknown's scale of zero drops its couplings; its unit diagonal is set below
    scale = np.where(free, 1.0 / np.sqrt(np.where(free, diag, 1.0)), 0.0)
    p, q = position[edges[:, 0]], position[edges[:, 1]]
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    in_band = hi < nbn
    w = d * int(np.max(hi[in_band] - lo[in_band], initial=0)) + d - 1
    band = np.zeros((nb, w + 1))
    coupling = np.zeros((nb, nk))
    schur = np.zeros((nk, nk))
    assemble_blocks(matrices, edges, scale, position, nbn, band, coupling, schur)
    unit = np.repeat(d * position, d) + np.tile(np.arange(d), n)  # positions of the unknowns
    fixed_at = unit[fixed]
    band[fixed_at[fixed_at < nb], w] = 1.0
    border_fixed = fixed_at[fixed_at >= nb] - nb
    schur[border_fixed, border_fixed] = 1.0
    order = (d * node_order[:, None] + np.arange(d)).ravel()
    order.setflags(write=False)
    return _factorise_bordered(
        band.T,
        coupling if nk else None,
        schur if nk else None,
        np.where(free, scale, 1.0)[order],
        order,
    )
