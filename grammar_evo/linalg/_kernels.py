"""Compiled loops of the linear algebra layer (numba): node-block assembly and orderings.

Each kernel takes C-contiguous float64 / int64 arrays. The assembly adds the entries in the
order the former ``bincount`` scatters did, so that its band is the same to the last bit. The
kernels fill arrays element by element, not by slice assignment, whose shape-mismatch error
path compiles numba's string formatting (seconds on the first, uncached run).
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
    indptr: np.ndarray,
    indices: np.ndarray,
    root: int,
    level: np.ndarray,
    queue: np.ndarray,
    offset: int,
) -> int:
    """Breadth-first search from ``root`` over the CSR graph: write the visit order into
    ``queue[offset:]`` and each reached node's distance into ``level`` (which must hold −1 for
    every node on entry); return the number of nodes reached. Neighbours are visited in CSR
    order."""
    level[root] = 0
    queue[offset] = root
    head, tail = offset, offset + 1
    while head < tail:
        node = queue[head]
        head += 1
        for k in range(indptr[node], indptr[node + 1]):
            other = indices[k]
            if level[other] < 0:
                level[other] = level[node] + 1
                queue[tail] = other
                tail += 1
    return tail - offset


@njit(cache=True)
def _index_order_pair(queue: np.ndarray, size: int, out: np.ndarray, offset: int) -> None:
    """Copy a component of one or two nodes from ``queue`` into ``out[offset:]`` by index."""
    a = queue[0]
    b = queue[size - 1]
    out[offset] = min(a, b)
    out[offset + size - 1] = max(a, b)


@njit(cache=True)
def _component_start(
    indptr: np.ndarray,
    indices: np.ndarray,
    first: int,
    level: np.ndarray,
    queue: np.ndarray,
    seen: np.ndarray,
) -> tuple[int, int]:
    """The size of the component of ``first`` (its nodes left in ``queue``, marked ``seen``,
    ``level`` reset to −1 on them) and its node of least degree, least index among those."""
    size = _breadth_first(indptr, indices, first, level, queue, 0)
    start = first
    for i in range(size):
        v = queue[i]
        seen[v] = True
        level[v] = -1
        degree, best = indptr[v + 1] - indptr[v], indptr[start + 1] - indptr[start]
        if degree < best or (degree == best and v < start):
            start = v
    return size, start


@njit(cache=True)
def _peripheral(indptr: np.ndarray, indices: np.ndarray, start: int, level: np.ndarray) -> int:
    """George and Liu's pseudo-peripheral node of the component of ``start`` (see
    :func:`grammar_evo.linalg.ordering.pseudo_peripheral_node`); ``level`` is scratch (−1)."""
    n = indptr.size - 1
    queue = np.empty(n, dtype=np.int64)
    node = start
    reached = _breadth_first(indptr, indices, node, level, queue, 0)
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
        reached = _breadth_first(indptr, indices, candidate, level, queue, 0)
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
        size, start = _component_start(indptr, indices, first, level, queue, seen)
        if size <= 2:
            _index_order_pair(queue, size, order, filled)
        else:
            root = _peripheral(indptr, indices, start, level)
            _breadth_first(indptr, indices, root, level, order, filled)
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


@njit(cache=True)
def _widest_level(level: np.ndarray, queue: np.ndarray, reached: int, depth: int) -> int:
    counts = np.zeros(depth + 1, dtype=np.int64)
    widest = 0
    for i in range(reached):
        x = level[queue[i]]
        counts[x] += 1
        widest = max(widest, counts[x])
    return widest


@njit(cache=True)
def _gps_levels(indptr, indices, u, lu, qu, reached, level):
    """Gibbs–Poole–Stockmeyer level of each node of the component of ``u`` (written into
    ``level``, −1 elsewhere) from the level structures of ``u`` (``lu``, visit order ``qu``)
    and of the node ``v`` of its last level whose structure is narrowest; False if no node of
    the last level has the eccentricity of ``u``."""
    n = indptr.size - 1
    depth = lu[qu[reached - 1]]
    lv, qv, best = (
        np.full(n, -1, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(0, np.int64),
    )
    best_width = n + 1
    for i in range(reached):
        candidate = qu[i]
        if lu[candidate] != depth:
            continue
        for i in range(n):
            lv[i] = -1
        r = _breadth_first(indptr, indices, candidate, lv, qv, 0)
        if lv[qv[r - 1]] != depth:
            continue
        width = _widest_level(lv, qv, r, depth)
        if width < best_width:
            best_width, best = width, lv.copy()
    if best.size == 0:
        return False
    width_u = _widest_level(lu, qu, reached, depth)
    counts = np.zeros(depth + 1, dtype=np.int64)
    for i in range(reached):
        x = qu[i]
        if lu[x] == depth - best[x]:
            level[x] = lu[x]
            counts[lu[x]] += 1
    # the other nodes split into connected parts, placed largest first by the levels of u or
    # those of v, whichever keeps the widest level they touch narrower
    part = np.full(n, -1, dtype=np.int64)
    members = np.empty(reached, dtype=np.int64)
    starts, sizes = np.zeros(reached + 1, np.int64), np.zeros(reached, np.int64)
    n_parts, filled = 0, 0
    for i in range(reached):
        x = qu[i]
        if level[x] >= 0 or part[x] >= 0:
            continue
        starts[n_parts] = filled
        part[x] = n_parts
        members[filled] = x
        head, filled = filled, filled + 1
        while head < filled:
            y = members[head]
            head += 1
            for k in range(indptr[y], indptr[y + 1]):
                z = indices[k]
                if level[z] < 0 and part[z] < 0:
                    part[z] = n_parts
                    members[filled] = z
                    filled += 1
        sizes[n_parts] = filled - starts[n_parts]
        n_parts += 1
    add_u, add_v = np.zeros(depth + 1, np.int64), np.zeros(depth + 1, np.int64)
    # parts by decreasing size, ties in order of discovery (an insertion sort: few parts)
    by_size = np.arange(n_parts)
    for i in range(1, n_parts):
        p, j = by_size[i], i
        while j > 0 and sizes[by_size[j - 1]] < sizes[p]:
            by_size[j] = by_size[j - 1]
            j -= 1
        by_size[j] = p
    for p in by_size:
        for j in range(depth + 1):
            add_u[j] = 0
            add_v[j] = 0
        for i in range(starts[p], starts[p] + sizes[p]):
            add_u[lu[members[i]]] += 1
            add_v[depth - best[members[i]]] += 1
        high_u, high_v = 0, 0
        for j in range(depth + 1):
            if add_u[j] > 0:
                high_u = max(high_u, counts[j] + add_u[j])
            if add_v[j] > 0:
                high_v = max(high_v, counts[j] + add_v[j])
        by_u = high_u < high_v or (high_u == high_v and width_u <= best_width)
        for i in range(starts[p], starts[p] + sizes[p]):
            x = members[i]
            level[x] = lu[x] if by_u else depth - best[x]
            counts[level[x]] += 1
    return True


@njit(cache=True)
def _number_by_levels(indptr, indices, u, level, qu, reached, out, offset):
    """Number the nodes level by level from ``u`` into ``out``: in each level first the
    neighbours of the previous level's nodes in their order, then the neighbours of the level's
    own numbered nodes, then its least-degree unnumbered node, until the level is done
    (neighbours in CSR order); ``out[offset:]`` receives the order."""
    n = indptr.size - 1
    numbered = np.zeros(n, dtype=np.bool_)
    depth = 0
    for i in range(reached):
        depth = max(depth, level[qu[i]])
    out[offset] = u
    numbered[u] = True
    filled, previous = offset + 1, offset  # out[previous:level_start] is the previous level
    level_start = offset
    for current in range(depth + 1):
        if current > 0:
            for i in range(previous, level_start):
                p = out[i]
                for k in range(indptr[p], indptr[p + 1]):
                    z = indices[k]
                    if level[z] == current and not numbered[z]:
                        numbered[z] = True
                        out[filled] = z
                        filled += 1
        scan = level_start
        while True:
            while scan < filled:
                p = out[scan]
                scan += 1
                for k in range(indptr[p], indptr[p + 1]):
                    z = indices[k]
                    if level[z] == current and not numbered[z]:
                        numbered[z] = True
                        out[filled] = z
                        filled += 1
            pick = -1
            for i in range(reached):
                z = qu[i]
                if level[z] == current and not numbered[z]:
                    dz = indptr[z + 1] - indptr[z]
                    if (
                        pick < 0
                        or dz < indptr[pick + 1] - indptr[pick]
                        or (dz == indptr[pick + 1] - indptr[pick] and z < pick)
                    ):
                        pick = z
            if pick < 0:
                break
            numbered[pick] = True
            out[filled] = pick
            filled += 1
        previous, level_start = level_start, filled


@njit(cache=True)
def level_order(indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Gibbs–Poole–Stockmeyer order of every component of the CSR graph (components and roots
    as :func:`cuthill_mckee`): nodes numbered by a level structure of (near) least width; a
    component whose last level has no node of the root's eccentricity is numbered as by
    :func:`cuthill_mckee`."""
    n = indptr.size - 1
    order = np.empty(n, dtype=np.int64)
    scratch = np.full(n, -1, dtype=np.int64)
    seen = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int64)
    level = np.full(n, -1, dtype=np.int64)
    filled = 0
    for first in range(n):
        if seen[first]:
            continue
        size, start = _component_start(indptr, indices, first, scratch, queue, seen)
        if size <= 2:
            _index_order_pair(queue, size, order, filled)
        else:
            root = _peripheral(indptr, indices, start, scratch)
            lu = np.full(n, -1, dtype=np.int64)
            reached = _breadth_first(indptr, indices, root, lu, queue, 0)
            if _gps_levels(indptr, indices, root, lu, queue, reached, level):
                _number_by_levels(indptr, indices, root, level, queue, reached, order, filled)
            else:
                for i in range(size):
                    order[filled + i] = queue[i]
        filled += size
    return order
