"""Bandwidth-reducing orders of the nodes of a sparse symmetric graph.

Banded Cholesky costs about ``n·b²`` for a band ``b``, so the order is worth care. scipy's
``reverse_cuthill_mckee`` starts each component at a node of least degree; on the dense meshes
here, whose poles make the least-degree node a poor start, that gives a band up to 1.25×
wider than starting from a pseudo-peripheral node (George & Liu, 1979) — 50 against 40 nodes
on the corner-pole pillow — i.e. a factorisation about 1.5× slower. A pole's fan of triangles
also widens any band, because its many neighbours cannot all be numbered close to it:
:func:`bordered_order` moves such hubs to a dense border eliminated last, when a cost model
says the narrower band pays for the border. George and Liu's root makes the longest level
structure, not the narrowest: where a mesh's middle is wider than its ends, as on the
corner-pole pillow (levels of up to 38 nodes), Gibbs, Poole and Stockmeyer's levels, taken
from both ends of a diameter, are narrower (30 there; a band of 36 against 40 nodes, a
factorisation 1.4 ms faster), so :func:`bordered_order` numbers by them where that pays; the
orders of :func:`rcm_order` stay Cuthill–McKee's. :func:`dof_order` turns a node order into an
order of a frame's degrees of freedom; :func:`zigzag_order` numbers a path or a cycle. The
breadth-first searches are compiled loops (:mod:`grammar_evo.linalg._kernels`), which take a
tenth of the time of scipy's csgraph calls on these graphs of a few hundred nodes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from grammar_evo.linalg._kernels import cuthill_mckee, level_order, peripheral_node

MAX_BORDER = 16
"""Most hub nodes moved to the border; more would make its dense Schur complement costly."""
MIN_HUB_DEGREE = 8
"""Fewest neighbours of a hub, whatever the size of the graph."""


def _neighbour_lists(n: int, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR ``indptr`` and ``indices`` (int64) of :func:`adjacency`."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    degree = np.bincount(rows, minlength=n)
    # one integer key (row, degree of column, column) sorts faster than a lexsort
    entries = np.argsort((rows * (degree.max(initial=0) + 1) + degree[cols]) * n + cols)
    indptr = np.concatenate([[0], np.cumsum(degree)]).astype(np.int64)
    return indptr, cols[entries]


def adjacency(n: int, edges: np.ndarray) -> sp.csr_matrix:
    """Symmetric CSR adjacency (ones) of ``n`` nodes and undirected ``edges`` (m, 2).

    Each row lists its neighbours by increasing degree, then index, so that a breadth-first
    search over it visits siblings in Cuthill–McKee order. A repeated edge is listed twice
    (and counts twice in the degree), which only changes the order of ties.
    """
    indptr, indices = _neighbour_lists(n, edges)
    return sp.csr_matrix((np.ones(indices.size), indices, indptr), shape=(n, n))


def _csr_arrays(graph: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(graph.indptr, dtype=np.int64), np.asarray(graph.indices, dtype=np.int64)


def pseudo_peripheral_node(graph: sp.csr_matrix, start: int) -> int:
    """A node of (nearly) greatest eccentricity in the component of ``start``.

    George and Liu's iteration: from the current node, take a least-degree node (the least
    index among ties) of the last level of its breadth-first level structure; repeat while
    the eccentricity grows.
    """
    return int(peripheral_node(*_csr_arrays(graph), start))


def reverse_cuthill_mckee(graph: sp.csr_matrix) -> np.ndarray:
    """Reverse Cuthill–McKee order of all nodes, each component from a pseudo-peripheral node.

    ``graph`` must come from :func:`adjacency`, whose neighbour lists are sorted by degree:
    breadth-first order over them is then the Cuthill–McKee order. Components follow each
    other in order of their least node index; a component of one or two nodes is taken in
    index order.
    """
    return cuthill_mckee(*_csr_arrays(graph))[::-1].copy()


def _rcm(n: int, edges: np.ndarray) -> np.ndarray:
    """:func:`reverse_cuthill_mckee` of :func:`adjacency` without building the sparse matrix."""
    return cuthill_mckee(*_neighbour_lists(n, edges))[::-1].copy()


def _narrow_order(n: int, edges: np.ndarray) -> np.ndarray:
    """The reverse Cuthill–McKee order of the graph, or its reversed Gibbs–Poole–Stockmeyer
    order if that has a narrower band (:func:`grammar_evo.linalg._kernels.level_order`)."""
    indptr, indices = _neighbour_lists(n, edges)
    rcm = cuthill_mckee(indptr, indices)[::-1].copy()
    gps = level_order(indptr, indices)[::-1].copy()
    return gps if bandwidth(gps, edges) < bandwidth(rcm, edges) else rcm


def rcm_order(n: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Return the reverse Cuthill–McKee order (from pseudo-peripheral nodes) of the graph with
    edges ``(rows[i], cols[i])``; diagonal entries are ignored."""
    edges = np.column_stack([rows, cols])
    return _rcm(n, edges[edges[:, 0] != edges[:, 1]])


def zigzag_order(n: int) -> np.ndarray:
    """Return the order ``0, 1, n-1, 2, n-2, ...``: a band of 2 for a path or a cycle numbered
    along itself (and of 2k for links k steps apart)."""
    order = np.empty(n, dtype=np.int64)
    order[0::2] = np.concatenate([[0], np.arange(n - 1, 0, -1)])[: (n + 1) // 2]
    order[1::2] = np.arange(1, n // 2 + 1)
    return order


def bandwidth(order: np.ndarray, edges: np.ndarray) -> int:
    """Largest position difference along an edge when the nodes are numbered by ``order``.

    Edges with a node absent from ``order`` are ignored.
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    position = np.full(int(max(edges.max(initial=-1), order.max(initial=-1))) + 1, -1)
    position[order] = np.arange(order.size)
    a, b = position[edges[:, 0]], position[edges[:, 1]]
    inside = (a >= 0) & (b >= 0)
    return int(np.max(np.abs(a[inside] - b[inside]), initial=0))


class BorderedOrder(NamedTuple):
    """Band nodes in elimination order, then the border nodes eliminated after them."""

    band: np.ndarray
    border: np.ndarray


def bordered_order(n: int, edges: np.ndarray) -> BorderedOrder:
    """Node order for a bordered band: the graph without its hubs in reverse Cuthill–McKee
    order, or in reversed Gibbs–Poole–Stockmeyer order where that is narrower, the hubs last.

    A node of ``k`` neighbours forces a band of at least ``k/2``; on a mesh, whose band is
    about ``√n``, it matters once ``k > √n / 2``. Hubs are such nodes with more than
    :data:`MIN_HUB_DEGREE` neighbours (at most :data:`MAX_BORDER`, the busiest). They go to
    the border only if the estimated factorisation cost
    ``n·b² + 2·n·b·h + h³/3`` (band ``b``, ``h`` border nodes) beats ``n·b₀²`` of the plain
    band ``b₀``, that of the same order with each hub put back at the median position of its
    neighbours; otherwise that plain order is returned, with an empty border. (Putting the
    hubs back costs one ordering instead of a second RCM of the whole graph.)
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    degree = np.bincount(edges.ravel(), minlength=n)
    hubs = np.flatnonzero(degree > max(MIN_HUB_DEGREE, np.sqrt(n) / 2))
    if hubs.size == 0:
        return BorderedOrder(_narrow_order(n, edges), np.zeros(0, np.int64))
    hubs = hubs[np.argsort(-degree[hubs], kind="stable")][:MAX_BORDER]
    hubs = np.sort(hubs)
    is_hub = np.zeros(n, dtype=bool)
    is_hub[hubs] = True
    on_hub = is_hub[edges]
    inner = edges[~on_hub.any(axis=1)]
    band = _narrow_order(n, inner)
    band = band[~is_hub[band]]
    plain = _with_hubs_back(band, hubs, edges[on_hub.any(axis=1)], n)
    b0, b, h = bandwidth(plain, edges), bandwidth(band, inner), hubs.size
    if n * b * b + 2 * n * b * h + h**3 / 3 < n * b0 * b0:
        return BorderedOrder(band, hubs)
    return BorderedOrder(plain, np.zeros(0, dtype=np.int64))


def _with_hubs_back(band: np.ndarray, hubs: np.ndarray, hub_edges: np.ndarray, n: int):
    """``band`` with each hub inserted at the median band position of its non-hub neighbours
    (at the end if it has none)."""
    position = np.full(n, -1.0)
    position[band] = np.arange(band.size)
    ends = np.vstack([hub_edges, hub_edges[:, ::-1]])
    ends = ends[np.isin(ends[:, 0], hubs) & (position[ends[:, 1]] >= 0)]
    where = np.array(
        [
            np.median(position[ends[ends[:, 0] == hub, 1]]) if (ends[:, 0] == hub).any() else n
            for hub in hubs
        ]
    )
    # a hub goes just after the neighbour at its median, ties broken by hub index
    key = np.concatenate([np.arange(band.size, dtype=float), where + 0.5])
    return np.concatenate([band, hubs])[np.argsort(key, kind="stable")]


def dof_order(nodes: BorderedOrder, free: np.ndarray) -> tuple[np.ndarray, int]:
    """Elimination order of the free DOFs from a node order; the DOFs of a node stay adjacent.

    Ordering the node graph (6× fewer vertices, 36× fewer entries than the DOF graph) gives the
    same bandwidth at a fraction of the cost.

    Parameters
    ----------
    nodes : BorderedOrder
        Band nodes in elimination order, then the border nodes.
    free : ndarray of bool, shape (6 * n_nodes,)

    Returns
    -------
    order : ndarray of int
        Reduced (free-DOF) indices in elimination order.
    n_border : int
        Number of free DOFs of the border nodes, the last of ``order``.
    """
    reduced = np.full(free.size, -1)
    reduced[free] = np.arange(np.count_nonzero(free))
    band = reduced[(6 * nodes.band[:, None] + np.arange(6)).ravel()]
    border = reduced[(6 * nodes.border[:, None] + np.arange(6)).ravel()]
    band, border = band[band >= 0], border[border >= 0]
    return np.concatenate([band, border]), int(border.size)
