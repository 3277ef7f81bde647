"""Bordered banded Cholesky of a matrix made of node blocks, laid out block by block.

A frame's stiffness couples the ``d = 6`` DOFs of a node with each other and with those of its
neighbours: it is a matrix of ``d × d`` node blocks. Numbering the unknowns node by node, with
the fixed DOFs kept as unit rows, every element's entries land at band slots that are one
per-element offset plus a table shared by all elements, instead of a position looked up for
each of the ``78 m`` entries (:meth:`grammar_evo.linalg.cholesky.BandedPattern.from_elements`):
the assembly into the band takes 1.5 ms instead of 2.35 ms on the 1020-bar pillow design A.
The unit rows change neither the solution nor the factor of the free DOFs, since nothing
couples to them.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.linalg.cholesky import BandedCholesky, SingularMatrixError, _factorise_bordered


def _slot_table(d: int, w: int) -> np.ndarray:
    # LAPACK upper band storage ab[w + i - j, j], held as its transpose (see BandedPattern):
    # entry (r, c) of a block whose first row and column are 0 sits at c (w + 1) + w + r - c
    r, c = np.meshgrid(np.arange(d), np.arange(d), indexing="ij")
    return c * (w + 1) + w + r - c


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
    m, d = matrices.shape[0], matrices.shape[1] // 2
    n = node_order.size
    nbn = n - n_border_nodes
    nb, nk = d * nbn, d * n_border_nodes
    position = np.empty(n, dtype=np.int64)
    position[node_order] = np.arange(n)
    dofs = (d * edges[:, :, None] + np.arange(d)).reshape(m, 2 * d)
    idx = np.arange(2 * d)
    diag = np.bincount(dofs.ravel(), matrices[:, idx, idx].ravel(), minlength=n * d)
    free = ~fixed
    if not (diag[free] > 0).all():
        bad = np.flatnonzero(free & ~(diag > 0))[0]
        raise SingularMatrixError(f"diagonal entry {diag[bad]:.3g} is not positive", int(bad))
    # a fixed unknown's scale of zero drops its couplings; its unit diagonal is set below
    scale = np.where(free, 1.0 / np.sqrt(np.where(free, diag, 1.0)), 0.0)
    s = scale[dofs]
    k = matrices * s[:, :, None] * s[:, None, :]
    p, q = position[edges[:, 0]], position[edges[:, 1]]
    swap = p > q
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    start, end = k[:, :d, :d], k[:, d:, d:]
    # the off-diagonal block with its rows at the node eliminated first
    off = np.where(swap[:, None, None], k[:, d:, :d], k[:, :d, d:]).reshape(m, d * d)
    in_band = hi < nbn
    w = d * int(np.max(hi[in_band] - lo[in_band], initial=0)) + d - 1
    table = _slot_table(d, w)
    upper = np.triu_indices(d)
    band_slots, band_values = [], []
    coupling_slots, coupling_values = [], []
    schur_slots, schur_values = [], []
    for node_pos, block in ((p, start), (q, end)):
        inside = node_pos < nbn
        band_slots.append((d * (w + 1) * node_pos[inside])[:, None] + table[upper])
        band_values.append(block[inside][:, upper[0], upper[1]])
        border = d * (node_pos[~inside] - nbn)
        schur_slots.append((border * nk + border)[:, None] + (upper[0] * nk + upper[1]))
        schur_values.append(block[~inside][:, upper[0], upper[1]])
    band_slots.append((d * (w + 1) * hi + d * (lo - hi))[in_band][:, None] + table.ravel())
    band_values.append(off[in_band])
    to_border = ~in_band & (lo < nbn)
    rows_cols = np.arange(d)[:, None] * nk + np.arange(d)
    coupling_slots.append((d * lo * nk + d * (hi - nbn))[to_border][:, None] + rows_cols.ravel())
    coupling_values.append(off[to_border])
    within = lo >= nbn
    schur_slots.append((d * (lo - nbn) * nk + d * (hi - nbn))[within][:, None] + rows_cols.ravel())
    schur_values.append(off[within])
    unit = np.repeat(d * position, d) + np.tile(np.arange(d), n)  # positions of the unknowns
    fixed_at = unit[fixed]
    band = np.bincount(
        np.concatenate([b.ravel() for b in band_slots]),
        np.concatenate([v.ravel() for v in band_values]),
        minlength=nb * (w + 1),
    ).reshape(nb, w + 1)
    band[fixed_at[fixed_at < nb], w] = 1.0
    coupling = schur = None
    if nk:
        coupling = np.bincount(
            np.concatenate([c.ravel() for c in coupling_slots]),
            np.concatenate([v.ravel() for v in coupling_values]),
            minlength=nb * nk,
        ).reshape(nb, nk)
        schur = np.bincount(
            np.concatenate([c.ravel() for c in schur_slots]),
            np.concatenate([v.ravel() for v in schur_values]),
            minlength=nk * nk,
        )
        border_fixed = fixed_at[fixed_at >= nb] - nb
        schur[border_fixed * nk + border_fixed] = 1.0
    order = (d * node_order[:, None] + np.arange(d)).ravel()
    order.setflags(write=False)
    return _factorise_bordered(band.T, coupling, schur, np.where(free, scale, 1.0)[order], order)
