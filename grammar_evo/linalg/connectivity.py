"""Singular systems found by structure: parts of a graph that nothing holds.

A force-density system or a frame's stiffness restricted to its free unknowns is singular
whenever a connected part of the structure holds no fixed vertex (no support): that part can
move as a whole (a graph Laplacian has the constant vector in its kernel, a frame its six
rigid-body modes). A Cholesky factorisation meets such a part only as a pivot that rounding
may leave at ``+1e-16`` rather than zero, so the solvers look for it in the graph first and
keep the pivot tolerance as a second line.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.linalg._kernels import component_labels


def unheld_part(n: int, edges: np.ndarray, held: np.ndarray) -> np.ndarray:
    """Return the vertices (sorted) of the connected part of the graph, with ``n`` vertices and
    undirected ``edges`` (m, 2), that holds the least vertex with no path to a ``held`` one;
    empty if every vertex is held or joined to a held vertex.

    Parameters
    ----------
    n : int
    edges : ndarray of int, shape (m, 2)
    held : ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        If ``held`` is not a boolean mask of shape (n,) or an edge names no vertex of the graph.
    """
    held = np.asarray(held)
    if held.shape != (n,) or held.dtype != bool:
        raise ValueError(f"held must be a bool mask of shape ({n},), got {held.dtype} {held.shape}")
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if edges.size and (edges.min() < 0 or edges.max() >= n):
        bad = np.flatnonzero(((edges < 0) | (edges >= n)).any(axis=1))[0]
        raise ValueError(f"edge {bad} {edges[bad].tolist()} names a vertex outside 0..{n - 1}")
    label = component_labels(n, np.ascontiguousarray(edges))
    anchored = np.zeros(n, dtype=bool)
    anchored[label[held]] = True
    loose = np.flatnonzero(~anchored[label])
    if loose.size == 0:
        return loose
    return np.flatnonzero(label == label[loose[0]])
