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


@njit(cache=True)
def _breadth_first(
    indptr: np.ndarray, indices: np.ndarray, root: int, level: np.ndarray, queue: np.ndarray
) -> int:
    """Breadth-first search from ``root`` over the CSR graph: write the visit order into
    ``queue`` and each reached node's distance into ``level`` (which must hold −1 for every
    node on entry); return the number of nodes reached. Neighbours are visited in CSR order."""
    level[root] = 0
    queue[0] = root
    head, tail = 0, 1
    while head < tail:
        node = queue[head]
        head += 1
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if level[other] < 0:
                level[other] = level[node] + 1
                queue[tail] = other
                tail += 1
    return tail


@njit(cache=True)
def _peripheral(indptr: np.ndarray, indices: np.ndarray, start: int, level: np.ndarray) -> int:
    """George and Liu's pseudo-peripheral node of the component of ``start`` (see
    :func:`grammar_evo.linalg.ordering.pseudo_peripheral_node`); ``level`` is scratch (−1)."""
    n = indptr.size - 1
    queue = np.empty(n, dtype=np.int64)
    node = start
    reached = _breadth_first(indptr, indices, node, level, queue)
    height = level[queue[reached - 1]]
    while True:
        # the least-degree node of the last level, the least index among ties
        candidate = -1
        for i in range(reached):
            v = queue[i]
            if level[v] == height:
                degree = indptr[v + 1] - indptr[v]
                best = indptr[candidate + 1] - indptr[candidate] if candidate >= 0 else 0
                if candidate < 0 or degree < best or (degree == best and v < candidate):
                    candidate = v
        for i in range(reached):
            level[queue[i]] = -1
        reached = _breadth_first(indptr, indices, candidate, level, queue)
        candidate_height = level[queue[reached - 1]]
        if candidate_height <= height:
            for i in range(reached):
                level[queue[i]] = -1
            return node
        node, height = candidate, candidate_height


@njit(cache=True)
def peripheral_node(indptr: np.ndarray, indices: np.ndarray, start: int) -> int:
    """Pseudo-peripheral node of the component of ``start`` in the CSR graph."""
    level = np.full(indptr.size - 1, -1, dtype=np.int64)
    return _peripheral(indptr, indices, start, level)


@njit(cache=True)
def cuthill_mckee(indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Cuthill–McKee order (not reversed) of every component of the CSR graph, components in
    order of their least node, each breadth first from a pseudo-peripheral node found from
    its least-degree node (components of one or two nodes in index order)."""
    n = indptr.size - 1
    order = np.empty(n, dtype=np.int64)
    level = np.full(n, -1, dtype=np.int64)
    seen = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int64)
    filled = 0
    for first in range(n):
        if seen[first]:
            continue
        size = _breadth_first(indptr, indices, first, level, queue)
        start = first
        for i in range(size):
            v = queue[i]
            seen[v] = True
            level[v] = -1
            degree, best = indptr[v + 1] - indptr[v], indptr[start + 1] - indptr[start]
            if degree < best or (degree == best and v < start):
                start = v
        if size <= 2:
            members = np.sort(queue[:size])
            order[filled : filled + size] = members
        else:
            root = _peripheral(indptr, indices, start, level)
            _breadth_first(indptr, indices, root, level, order[filled:])
            for i in range(filled, filled + size):
                level[order[i]] = -1
        filled += size
    return order


@njit(cache=True)
def component_labels(n: int, edges: np.ndarray) -> np.ndarray:
    """Label (n,) of each vertex's connected component under the undirected ``edges`` (m, 2):
    the least vertex of the component (union–find, each root the least vertex of its set)."""
    parent = np.arange(n)
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    for v in range(n):
        # parents are less than their children, so a vertex's parent already holds its root
        parent[v] = parent[parent[v]]
    return parent
