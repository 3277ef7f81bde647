"""Mesh equality: graph isomorphism of edge graphs with 'boundary' edges and 'pole' vertices.

:func:`is_isomorphic` and :func:`isomorphisms` use networkx's VF2, as in the paper.
:func:`canonical_key` gives an exact hashable key of the isomorphism class from a canonical
labelling with BLISS (through igraph). BLISS colours vertices only, so every boundary edge is
subdivided by an extra vertex of its own colour; poles get a third colour. The subdivided
coloured graph determines the edge graph with its labels and back, so two meshes get equal keys
exactly when their labelled edge graphs are isomorphic.

Extra vertex labels (``labels=``, e.g. which vertices a design problem anchors on its
supports) refine the classes: keys are then equal exactly when an isomorphism also maps each
vertex to one of the same label; all-zero labels give the plain key.
"""

from __future__ import annotations

from collections.abc import Iterator

import networkx as nx
import numpy as np
from networkx.algorithms.isomorphism import GraphMatcher

from grammar_evo.mesh.quadmesh import QuadMesh

_VERTEX, _POLE, _BOUNDARY_EDGE = 0, 1, 2


def mesh_graph(mesh: QuadMesh) -> nx.Graph:
    """Return the edge graph of a mesh: edges carry ``boundary`` (bool), vertices ``pole``."""
    g = nx.Graph()
    poles = mesh.poles
    g.add_nodes_from((v, {"pole": v in poles}) for v in range(mesh.n_vertices))
    bnd = mesh.boundary_edges
    g.add_edges_from((u, v, {"boundary": (u, v) in bnd}) for (u, v) in mesh.edges)
    return g


def _invariants(mesh: QuadMesh) -> tuple:
    """Cheap isomorphism invariants: counts and the sorted (valence, boundary, pole) list."""
    bnd = mesh.boundary_vertices
    poles = mesh.poles
    sig = sorted((val, v in bnd, v in poles) for v, val in enumerate(mesh.valences))
    return (mesh.n_vertices, len(mesh.edges), len(mesh.boundary_edges), len(poles), tuple(sig))


def mesh_matcher(a: QuadMesh, b: QuadMesh) -> GraphMatcher:
    """Return the VF2 matcher of the labelled edge graphs of ``a`` and ``b`` (no pre-check)."""
    return GraphMatcher(
        mesh_graph(a),
        mesh_graph(b),
        node_match=lambda x, y: x["pole"] == y["pole"],
        edge_match=lambda x, y: x["boundary"] == y["boundary"],
    )


def is_isomorphic(a: QuadMesh, b: QuadMesh) -> bool:
    """Return True when the labelled edge graphs of ``a`` and ``b`` are isomorphic (VF2).

    Examples
    --------
    >>> ge.is_isomorphic(ge.grid(3, 2), ge.grid(2, 3))
    True
    >>> ge.is_isomorphic(ge.grid(3, 2), ge.grid(6, 1))  # both have 5 strips
    False
    """
    if _invariants(a) != _invariants(b):
        return False
    return mesh_matcher(a, b).is_isomorphic()


def isomorphisms(a: QuadMesh, b: QuadMesh) -> Iterator[dict[int, int]]:
    """Yield every vertex bijection ``a → b`` preserving edges, boundary edges and poles."""
    if _invariants(a) != _invariants(b):
        return
    yield from mesh_matcher(a, b).isomorphisms_iter()


_MAX_LABEL = 62
"""Largest extra vertex label: colours are stored as int8 in the key."""


def _vertex_colours(mesh: QuadMesh, labels: np.ndarray | None) -> list[int]:
    """Colour 0/1 (plain/pole) for label 0, so unlabelled keys are the plain ones; a label
    L > 0 takes the colours 3 + 2 (L - 1) (+1 for a pole), apart from the boundary edges'."""
    n = mesh.n_vertices
    pole = np.zeros(n, dtype=np.int64)
    pole[list(mesh.poles)] = 1
    if labels is None:
        return (pole * _POLE).tolist()
    lab = np.asarray(labels)
    if lab.shape != (n,) or lab.dtype.kind not in "iub":
        raise ValueError(
            f"vertex labels must be {n} integers (one per vertex), got shape "
            f"{lab.shape} of {lab.dtype}"
        )
    if lab.size and (lab.min() < 0 or lab.max() > _MAX_LABEL):
        v = int(np.flatnonzero((lab < 0) | (lab > _MAX_LABEL))[0])
        raise ValueError(f"vertex {v} has label {int(lab[v])}, outside 0..{_MAX_LABEL}")
    lab = lab.astype(np.int64)
    return np.where(lab == 0, pole * _POLE, 3 + 2 * (lab - 1) + pole).tolist()


def _coloured_graph(
    mesh: QuadMesh, labels: np.ndarray | None = None
) -> tuple[int, list[tuple[int, int]], list[int]]:
    n = mesh.n_vertices
    colours = _vertex_colours(mesh, labels)
    bnd = mesh.boundary_edges
    edges = []
    extra = n
    for u, v in mesh.edges:
        if (u, v) in bnd:
            edges.append((u, extra))
            edges.append((extra, v))
            colours.append(_BOUNDARY_EDGE)
            extra += 1
        else:
            edges.append((u, v))
    return extra, edges, colours


def _canonical_labelling(mesh: QuadMesh, labels: np.ndarray | None = None):
    # imported on first use: igraph imports matplotlib, which the library does not load on import
    import igraph

    n, edges, colours = _coloured_graph(mesh, labels)
    g = igraph.Graph(n=n, edges=edges)
    # igraph's vector lists, for each canonical position, the vertex placed there
    order_of = np.asarray(g.canonical_permutation(color=colours), dtype=np.int64)
    perm = np.empty(n, dtype=np.int64)
    perm[order_of] = np.arange(n)
    return n, edges, colours, perm


def canonical_labels(mesh: QuadMesh) -> np.ndarray:
    """Return the canonical label of each vertex: isomorphic meshes get labellings under which
    they are the same labelled graph."""
    return _canonical_labelling(mesh)[3][: mesh.n_vertices]


def canonical_key(mesh: QuadMesh, labels: np.ndarray | None = None) -> bytes:
    """Return an exact key of the isomorphism class of ``mesh``: equal keys iff isomorphic.

    With ``labels`` (one non-negative int per vertex, at most 62), keys are equal iff an
    isomorphism maps every vertex to one of the same label; all-zero labels give the plain key.

    Raises
    ------
    ValueError
        If ``labels`` is not one integer per vertex within 0..62.

    Examples
    --------
    >>> ge.canonical_key(ge.grid(3, 2)) == ge.canonical_key(ge.grid(2, 3))
    True
    >>> ge.canonical_key(ge.grid(3, 2)) == ge.canonical_key(ge.grid(6, 1))
    False
    """
    n, edges, colours, perm = _canonical_labelling(mesh, labels)
    e = perm[np.asarray(edges, dtype=np.int64)]
    e.sort(axis=1)
    order = np.lexsort((e[:, 1], e[:, 0]))
    relabelled = np.empty(n, dtype=np.int64)
    relabelled[perm] = np.asarray(colours, dtype=np.int64)
    header = np.array([n, len(edges)], dtype=np.int64)
    return b"".join(
        (
            header.tobytes(),
            relabelled.astype(np.int8).tobytes(),
            e[order].astype(np.int32).tobytes(),
        )
    )


def anchored_key(mesh: QuadMesh, labellings: np.ndarray | None) -> bytes:
    """Return the smallest :func:`canonical_key` of ``mesh`` over equivalent vertex labellings.

    ``labellings`` (k, n) are the labellings a problem's symmetry makes equivalent (the same
    anchors with the features permuted by each symmetry); the least key is the same for every
    member of an orbit. None or an empty array gives the plain key.

    Raises
    ------
    ValueError
        If a labelling is not one integer per vertex within 0..62.

    Examples
    --------
    >>> g = ge.grid(2, 1)  # a corner (vertex 0 or 5) labelled is one class, a side's middle
    >>> labelled = [np.eye(6, dtype=int)[v] for v in (0, 5, 2)]  # vertex 2 another
    >>> [anchored_key(g, lab[None]) == anchored_key(g, labelled[0][None]) for lab in labelled]
    [True, True, False]
    """
    if labellings is None or len(labellings) == 0:
        return canonical_key(mesh)
    rows = np.atleast_2d(np.asarray(labellings))
    return min(canonical_key(mesh, row) for row in rows)
