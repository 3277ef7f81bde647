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

import weakref
from collections import deque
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


def _vertex_colours(pole: np.ndarray, labels: np.ndarray | None) -> np.ndarray:
    """Colour 0/1 (plain/pole, ``pole`` per vertex) for label 0, so unlabelled keys are the
    plain ones; a label L > 0 takes the colours 3 + 2 (L - 1) (+1 for a pole), apart from the
    boundary edges'. ``labels`` is one labelling (n,) or several (k, n), giving as many rows."""
    n = len(pole)
    if labels is None:
        return pole
    lab = np.asarray(labels)
    if lab.shape[-1:] != (n,) or lab.ndim > 2 or lab.dtype.kind not in "iub":
        raise ValueError(
            f"vertex labels must be {n} integers (one per vertex), got shape "
            f"{lab.shape[-1:] if lab.ndim == 2 else lab.shape} of {lab.dtype}"
        )
    if lab.size and (lab.min() < 0 or lab.max() > _MAX_LABEL):
        rows = np.atleast_2d(lab)
        bad = (rows < 0) | (rows > _MAX_LABEL)
        row = int(bad.any(axis=1).argmax())  # the first labelling at fault
        v = int(np.flatnonzero(bad[row])[0])
        raise ValueError(f"vertex {v} has label {int(rows[row, v])}, outside 0..{_MAX_LABEL}")
    lab = lab.astype(np.int64)
    return np.where(lab == 0, pole, 3 + 2 * (lab - 1) + pole)


class _ColouredGraph:
    """The edge graph of a mesh with every boundary edge subdivided, as BLISS labels it: built
    once, then labelled canonically under any vertex colouring (the plain one and the
    anchored ones of :func:`design_keys` share it).

    Vertex ``n + i`` subdivides the i-th boundary edge in sorted edge order, and an edge list
    runs in that order (a boundary edge as its two halves), so the graph, and with it BLISS's
    labelling, is the same whichever key asks for it.
    """

    def __init__(self, mesh: QuadMesh):
        n = mesh.n_vertices
        # no reference to the mesh: graphs are cached by a weak reference to it
        self.pole = np.zeros(n, dtype=np.int64)
        self.pole[list(mesh.poles)] = _POLE
        # the undirected edges in sorted order, as QuadMesh.edges lists them: an inner edge
        # once, as its half-edge going up, a boundary edge as it is
        t = mesh._topology
        u, v, inner = t.src[t.ids], t.dst[t.ids], t.twin[t.ids] >= 0
        once = (u < v) | ~inner
        lo, hi = np.minimum(u, v)[once], np.maximum(u, v)[once]
        order = np.argsort(lo * n + hi)
        pairs = np.stack([lo[order], hi[order]], axis=1)
        on_boundary = ~inner[once][order]
        count = 1 + on_boundary
        start = np.cumsum(count) - count
        extra = n + np.arange(int(on_boundary.sum()), dtype=np.int64)
        edges = np.empty((int(count.sum()), 2), dtype=np.int64)
        edges[start[~on_boundary]] = pairs[~on_boundary]
        first = start[on_boundary]
        edges[first, 0] = pairs[on_boundary, 0]
        edges[first, 1] = extra
        edges[first + 1, 0] = extra
        edges[first + 1, 1] = pairs[on_boundary, 1]
        self.n = n + len(extra)
        self.edges = edges
        self.n_boundary = len(extra)
        self._graph = None
        self._plain: np.ndarray | None = None

    def colours(self, labels: np.ndarray | None = None) -> np.ndarray:
        """Every vertex's colour, the subdividing ones last; one row per labelling when
        ``labels`` holds several (k, n)."""
        vertex = _vertex_colours(self.pole, labels)
        out = np.full(vertex.shape[:-1] + (self.n,), _BOUNDARY_EDGE, dtype=np.int64)
        out[..., : len(self.pole)] = vertex
        return out

    def plain_labelling(self) -> np.ndarray:
        """:meth:`labelling` under the plain colours (kept: the topology key and the strip
        order of a density reduction ask for it of one mesh)."""
        if self._plain is None:
            self._plain = self.labelling(self.colours())
        return self._plain

    def labelling(self, colours: np.ndarray) -> np.ndarray:
        """The canonical position of every vertex under ``colours``."""
        if self._graph is None:
            # imported on first use: igraph imports matplotlib, which the library does not
            # load on import
            import igraph

            self._graph = igraph.Graph(n=self.n, edges=self.edges.tolist())
        # igraph's vector lists, for each canonical position, the vertex placed there
        order_of = np.asarray(
            self._graph.canonical_permutation(color=colours.tolist()), dtype=np.int64
        )
        perm = np.empty(self.n, dtype=np.int64)
        perm[order_of] = np.arange(self.n)
        return perm

    def key(self, colours: np.ndarray | None = None) -> bytes:
        """The canonical form under ``colours`` (None: the plain ones) as bytes: header,
        colours, sorted edges."""
        if colours is None:
            return self._least([(self.colours(), self.plain_labelling())])
        return self.least_key([colours])

    def least_key(self, colourings) -> bytes:
        """The least :meth:`key` over several colourings (rows, of the same number of
        vertices)."""
        return self._least([(colours, self.labelling(colours)) for colours in colourings])

    def _least(self, labelled) -> bytes:
        """The least key over ``(colours, canonical positions)`` pairs. The keys share their
        header and have colour parts of one length, so the least key has the least colour
        part: only the colourings that tie on it need their edges."""
        header = np.array([self.n, len(self.edges)], dtype=np.int64).tobytes()
        colours, perms = zip(*labelled, strict=True)
        perm = np.array(perms, dtype=np.int64)
        relabelled = np.empty_like(perm)
        np.put_along_axis(relabelled, perm, np.array(colours, dtype=np.int64), axis=1)
        parts = [row.tobytes() for row in relabelled.astype(np.int8)]
        least = min(parts)
        ties = [i for i, part in enumerate(parts) if part == least]
        return min(header + least + self._edge_part(perm[i]) for i in ties)

    def _edge_part(self, perm: np.ndarray) -> bytes:
        """The edges under the canonical positions ``perm``, sorted, as bytes."""
        e = perm[self.edges]
        e.sort(axis=1)
        order = np.lexsort((e[:, 1], e[:, 0]))
        return e[order].astype(np.int32).tobytes()


_RECENT: deque[tuple[weakref.ref, _ColouredGraph]] = deque(maxlen=2)
"""The coloured graphs of the last meshes asked for a key or labels (while they live): a
design mesh that density reduction leaves as decoded is labelled once for its strip order and
its keys. Only a few: meshes held by the thousands (an enumeration's) keep no graphs."""


def _graph_of(mesh: QuadMesh) -> _ColouredGraph:
    for ref, graph in _RECENT:
        if ref() is mesh:
            return graph
    graph = _ColouredGraph(mesh)
    _RECENT.append((weakref.ref(mesh), graph))
    return graph


def canonical_labels(mesh: QuadMesh) -> np.ndarray:
    """Return the canonical label of each vertex: isomorphic meshes get labellings under which
    they are the same labelled graph."""
    return _graph_of(mesh).plain_labelling()[: mesh.n_vertices].copy()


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
    graph = _graph_of(mesh)
    if labels is None:
        return graph.key()
    if np.ndim(labels) != 1:
        raise ValueError(
            f"vertex labels must be {mesh.n_vertices} integers (one per vertex), got shape "
            f"{np.shape(labels)}"
        )
    return graph.key(graph.colours(labels))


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
    return design_keys(mesh, labellings)[1]


def design_keys(mesh: QuadMesh, labellings: np.ndarray | None) -> tuple[bytes, bytes]:
    """Return the :func:`canonical_key` of ``mesh`` and its :func:`anchored_key` under
    ``labellings``, from one coloured graph (the two keys a design space gives a mesh).

    Raises
    ------
    ValueError
        If a labelling is not one integer per vertex within 0..62.

    Examples
    --------
    >>> g = ge.grid(2, 1)
    >>> plain, anchored = design_keys(g, np.eye(6, dtype=int)[[0, 5]])
    >>> plain == ge.canonical_key(g), anchored == anchored_key(g, np.eye(6, dtype=int)[[5]])
    (True, True)
    """
    graph = _graph_of(mesh)
    plain = graph.key()
    if labellings is None or len(labellings) == 0:
        return plain, plain
    return plain, graph.least_key(graph.colours(np.atleast_2d(np.asarray(labellings))))
