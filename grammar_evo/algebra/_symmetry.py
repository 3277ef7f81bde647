"""Exact keys and symmetries for the search: oriented face structures and strip automorphisms.

Both use BLISS through igraph (vertex-coloured graphs). :func:`face_key` identifies collapsed
face lists up to relabelling (orientation included), :func:`strip_symmetries` gives the
automorphisms of a mesh acting on its strips, and :func:`orbit` closes a set of strips under
them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammar_evo.mesh.quadmesh import QuadMesh

if TYPE_CHECKING:
    import igraph


def face_key(cycles, poles) -> bytes:
    """Canonical key of oriented faces given as vertex cycles (a 3-cycle starts at its pole).

    Graph: a node per vertex (pole or not), per face and, for each directed side u → w of a
    face, two nodes a (beside u and the face) and b (beside a and w), so that BLISS sees the
    orientation; the side leaving a pseudo-quad's pole has its own colour.
    """
    index: dict[int, int] = {}
    colours: list[int] = []
    for c in cycles:
        for v in c:
            if v not in index:
                index[v] = len(colours)
                colours.append(1 if v in poles else 0)
    edges = []
    for c in cycles:
        face = len(colours)
        colours.append(2)
        k = len(c)
        for i in range(k):
            a, b = len(colours), len(colours) + 1
            colours += [4 if k == 3 and i == 0 else 3, 5]
            edges += [(a, face), (a, index[c[i]]), (a, b), (b, index[c[(i + 1) % k]])]
    import igraph  # on first use: igraph imports matplotlib (see mesh.isomorphism)

    g = igraph.Graph(n=len(colours), edges=edges)
    order = g.canonical_permutation(color=colours)
    perm = [0] * len(order)
    for pos, v in enumerate(order):
        perm[v] = pos
    canon = sorted((min(perm[u], perm[v]), max(perm[u], perm[v])) for u, v in edges)
    relabelled = [0] * len(colours)
    for v, col in enumerate(colours):
        relabelled[perm[v]] = col
    return repr((relabelled, canon)).encode()


def _coloured_graph(mesh: QuadMesh) -> igraph.Graph:
    """The edge graph with boundary edges subdivided by vertices of their own colour and
    poles coloured, as for :func:`grammar_evo.mesh.isomorphism.canonical_key`."""
    n = mesh.n_vertices
    colours = [0] * n
    for v in mesh.poles:
        colours[v] = 1
    bnd = mesh.boundary_edges
    edges = []
    for u, v in mesh.edges:
        if (u, v) in bnd:
            edges += [(u, len(colours)), (len(colours), v)]
            colours.append(2)
        else:
            edges.append((u, v))
    import igraph  # on first use: igraph imports matplotlib (see mesh.isomorphism)

    g = igraph.Graph(n=len(colours), edges=edges)
    g.vs["colour"] = colours
    return g


def strip_symmetries(mesh: QuadMesh) -> tuple[tuple[int, ...], ...]:
    """Return generators of the mesh's automorphism group acting on its strips.

    Each generator maps every strip's rungs onto the rungs of one strip; if a generator of
    the edge graph does not (it moves faces), no symmetry is used and ``()`` is returned.
    """
    g = _coloured_graph(mesh)
    structure = mesh.strips
    out = []
    for perm in g.automorphism_group(color=g.vs["colour"]):
        image = []
        for strip in structure.strips:
            targets = set()
            for a, b in strip.rungs:
                if a != b:
                    u, v = perm[a], perm[b]
                    targets.add(structure.edge_strip.get((u, v) if u < v else (v, u)))
            if len(targets) != 1 or None in targets:
                return ()
            image.append(targets.pop())
        if sorted(image) != list(range(len(image))):
            return ()
        out.append(tuple(image))
    return tuple(out)


def orbit(strips: tuple[int, ...], generators) -> set[tuple[int, ...]]:
    """Return the orbit of a sorted set of strips under the group the generators span."""
    seen = {strips}
    todo = [strips]
    while todo:
        cur = todo.pop()
        for gen in generators:
            img = tuple(sorted(gen[s] for s in cur))
            if img not in seen:
                seen.add(img)
                todo.append(img)
    return seen
