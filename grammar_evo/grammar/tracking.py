"""Carrying polyedges over strip rules, and sequences of strip additions.

After a deletion a polyedge follows the vertex map and loses the steps that collapsed. After an
addition each vertex of the polyedge may have several copies; the updated polyedge is a path
through copies that projects back onto the old one (steps between two copies of the same
vertex, along a rung of the new strip, are allowed, never twice along the same rung) and keeps
its end conditions: a boundary end stays on the boundary, a pole end stays a pole end, a closed
polyedge closes on the copy it starts from. Among those paths it takes, in this order:

1. the fewest rung steps inside the polyedge: it crosses the new strip only where it must;
2. at a boundary end reached along a boundary edge, the copy of lowest valence: a polyedge that
   ran along the boundary into a corner still ends at the corner when the strip it lost there
   is added back (a plain shortest path, as in the paper, stops one edge short);
3. the fewest rung steps at its ends.

This is still a guess where a deletion lost information (which copy a collapsed end came from),
but it restores strips deleted one by one from grids and annuli exactly (see the property
tests). The search is a Dijkstra over (position, copy, start copy, rungs used) states, so it
terminates on closed interior loops like on anything else.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from heapq import heappop, heappush
from itertools import count, pairwise

from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.addition import Addition, add_strip
from grammar_evo.grammar.deletion import Deletion
from grammar_evo.mesh.polyedges import (
    Polyedge,
    PolyedgeParts,
    check_path,
    parse_polyedge,
    polyedge_ends,
)
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.strips import BOUNDARY


def update_polyedge(polyedge: Sequence[int], result: Addition | Deletion) -> Polyedge:
    """Return ``polyedge`` of the mesh before ``result`` as a polyedge of the mesh after it.

    After a :class:`~grammar_evo.grammar.deletion.Deletion` the vertices are mapped and repeats
    collapsed: the polyedge may shrink to a single vertex ``(v,)``, or become invalid for an
    addition (e.g. a closed one reduced to two vertices). After an
    :class:`~grammar_evo.grammar.addition.Addition` it is the path through copies described in the
    module docstring; a single vertex split in two by the new strip becomes the rung between
    its two copies (so a strip that had shrunk to a vertex can be added back), otherwise it
    stays a single vertex. Pole marks stay.

    Raises
    ------
    PolyedgeError
        If a vertex of the polyedge vanished in the deletion, the deletion has no result mesh,
        the polyedge is not along edges of the mesh the addition was applied to, or no path
        keeps its end conditions without using a rung twice (it would have to cross the new
        strip twice at the same vertex).
    """
    parts = parse_polyedge(polyedge)
    if isinstance(result, Deletion):
        return _after_deletion(parts, result, polyedge)
    if isinstance(result, Addition):
        return _after_addition(parts, result, polyedge)
    raise TypeError(f"result must be an Addition or a Deletion, got {type(result).__name__}")


def _after_deletion(parts: PolyedgeParts, deletion: Deletion, polyedge) -> Polyedge:
    if deletion.mesh is None:
        raise PolyedgeError(f"the deletion has no result mesh: {deletion.reason}")
    vmap = deletion.vertex_map
    path: list[int] = []
    for v in parts.path:
        if v not in vmap:
            raise PolyedgeError(f"polyedge {tuple(polyedge)}: vertex {v} vanished in the deletion")
        w = vmap[v]
        if not path or path[-1] != w:
            path.append(w)
    if len(set(path)) == 1:
        return (path[0],)
    return PolyedgeParts(tuple(path), parts.closed, parts.pole_marks).encode()


def _after_addition(parts: PolyedgeParts, add: Addition, polyedge) -> Polyedge:
    copies = add.vertex_map
    path = parts.path
    for v in path:
        if v not in copies:
            raise PolyedgeError(f"polyedge {tuple(polyedge)}: vertex {v} is not in the mesh")
    if len(path) == 1:
        cs = copies[path[0]]
        if len(cs) == 2 and cs[1] in add.mesh.vertex_neighbours(cs[0]):
            return cs
        return (cs[0],)
    for a, b in pairwise(path):
        if b not in add.source.vertex_neighbours(a):
            raise PolyedgeError(
                f"polyedge {tuple(polyedge)}: ({a}, {b}) is not an edge of the "
                "mesh the strip was added to"
            )
    found = _shortest_track(parts, polyedge_ends(add.source, polyedge), add)
    if found is None:
        # it would have to cross the new strip twice through the same rung
        raise PolyedgeError(
            f"polyedge {tuple(polyedge)} has no continuous copy keeping its "
            "end conditions without using a rung of the new strip twice"
        )
    return PolyedgeParts(found, parts.closed, parts.pole_marks).encode()


def _shortest_track(parts: PolyedgeParts, ends: tuple[str, ...], add: Addition):
    """The path of the module docstring, or None; costs are (inner rungs, end valences, end
    rungs), compared in that order."""
    mesh = add.mesh
    copies = add.vertex_map
    bnd = mesh.boundary_vertices
    bnd_edges = mesh.boundary_edges
    path = parts.path
    last = len(path) - 1
    closed = parts.closed
    valence = mesh.valences

    def end_ok(c: int, condition: str) -> bool:
        return condition != BOUNDARY or c in bnd

    def penalty(c: int, along: bool, condition: str) -> int:
        return valence[c] if along and condition == BOUNDARY else 0

    tick = count()
    heap: list = []
    for c in copies[path[0]]:
        if closed or end_ok(c, ends[0]):
            heappush(heap, ((0, 0, 0), next(tick), 0, c, c, frozenset(), None, False))
    seen = set()
    while heap:
        cost, _, i, c, c0, used, parent, along = heappop(heap)
        if i > last:  # a finished path: the first one popped is the best
            out = []
            while parent is not None:
                out.append(parent[0])
                parent = parent[1]
            return tuple(reversed(out))
        key = (i, c, c0, used, along)
        if key in seen:
            continue
        seen.add(key)
        node = (c, parent)
        inner, pen, outer = cost
        if i == last and (c == c0 if closed else end_ok(c, ends[1])):
            extra = 0 if closed else penalty(c, along, ends[1])
            heappush(
                heap, ((inner, pen + extra, outer), next(tick), i + 1, c, c0, used, node, along)
            )
        around = mesh.vertex_neighbours(c)
        if i < last:
            for c2 in copies[path[i + 1]]:
                if c2 in around:
                    b = ((c, c2) if c < c2 else (c2, c)) in bnd_edges
                    extra = penalty(c0, b, ends[0]) if i == 0 and not closed else 0
                    heappush(
                        heap,
                        ((inner, pen + extra, outer), next(tick), i + 1, c2, c0, used, node, b),
                    )
        at_end = not closed and (i == 0 or i == last)
        for c2 in copies[path[i]]:
            if c2 != c and c2 in around:
                rung = (c, c2) if c < c2 else (c2, c)
                if rung not in used:
                    step = (inner, pen, outer + 1) if at_end else (inner + 1, pen, outer)
                    heappush(heap, (step, next(tick), i, c2, c0, used | {rung}, node, along))
    return None


@dataclass(frozen=True)
class StripAdditions:
    """The result of :func:`add_strips`.

    Attributes
    ----------
    mesh : QuadMesh
        The final mesh.
    source : QuadMesh
        The mesh the strips were added to.
    steps : tuple of Addition
        The additions applied, in order.
    order : tuple of int
        The input polyedges in the order they were taken (applied or skipped).
    polyedges : tuple of tuple of int
        For each input polyedge: the updated polyedge the strip was added along, or what it
        had become when skipped.
    strips : tuple of (int or None)
        For each input polyedge: the index of its strip in ``mesh.strips``, None if skipped.
    skipped : dict
        Input index → why no strip was added (e.g. it shrank to a single vertex).
    vertex_map : dict
        Vertex of ``source`` → its copies in ``mesh``.
    """

    mesh: QuadMesh
    source: QuadMesh = field(repr=False)
    steps: tuple[Addition, ...] = field(repr=False)
    order: tuple[int, ...]
    polyedges: tuple[Polyedge, ...]
    strips: tuple[int | None, ...]
    skipped: dict[int, str]
    vertex_map: dict[int, tuple[int, ...]] = field(repr=False)


def add_strips(
    mesh: QuadMesh, polyedges: Sequence[Sequence[int]], longest_first: bool = True
) -> StripAdditions:
    """Add strips along several polyedges of ``mesh`` in sequence, updating the others after
    each addition (:func:`update_polyedge`).

    As in the paper the longest polyedges (most edges) go first, since a polyedge that is a
    single vertex may become an edge once other strips are added; pass
    ``longest_first=False`` to keep the given order. A polyedge along which no strip can be
    added when its turn comes (a single vertex, an edge used twice, ...; see
    :func:`grammar_evo.mesh.polyedges.check_polyedge`), or that could not be carried over an
    earlier addition, is skipped and recorded with the reason in ``skipped``.

    Raises
    ------
    PolyedgeError
        If an input polyedge is not a path along edges of ``mesh``; the message gives its
        index.

    Examples
    --------
    >>> result = ge.add_strips(ge.grid(2, 1), [[2, 3], [0, 2, 4]])  # a column, then a row
    >>> ge.is_isomorphic(result.mesh, ge.grid(3, 2)), result.skipped
    (True, {})
    """
    current = []
    n_edges = []
    for i, pe in enumerate(polyedges):
        try:
            parts = check_path(mesh, pe, repeated_edges=True)
        except PolyedgeError as err:
            raise PolyedgeError(f"polyedge {i}: {err}") from err
        current.append(parts.encode())
        n_edges.append(parts.n_edges)
    order = (
        sorted(range(len(current)), key=lambda i: -n_edges[i])
        if longest_first
        else list(range(len(current)))
    )
    steps: list[Addition] = []
    used: list[Polyedge | None] = [None] * len(current)
    crossing: dict[int, tuple[int, int]] = {}
    skipped: dict[int, str] = {}
    vertex_map = {v: (v,) for v in range(mesh.n_vertices)}
    now = mesh
    lost: dict[int, str] = {}
    for k, i in enumerate(order):
        pe = current[i]
        used[i] = pe
        if i in lost:
            skipped[i] = lost[i]
            continue
        if len(pe) == 1:
            skipped[i] = f"the single vertex {pe[0]}: no edge to add a strip along"
            continue
        try:
            step = add_strip(now, pe)
        except PolyedgeError as err:
            skipped[i] = str(err)
            continue
        steps.append(step)
        crossing[i] = step.crossing
        now = step.mesh
        for j in order[k + 1 :]:
            if j not in lost:
                try:
                    current[j] = update_polyedge(current[j], step)
                except PolyedgeError as err:
                    lost[j] = f"after adding polyedge {i}: {err}"
        vertex_map = {
            v: tuple(c2 for c in cs for c2 in step.vertex_map[c]) for v, cs in vertex_map.items()
        }
    face_strips = now.strips.face_strips
    return StripAdditions(
        mesh=now,
        source=mesh,
        steps=tuple(steps),
        order=tuple(order),
        polyedges=tuple(used),  # type: ignore[arg-type]
        strips=tuple(
            face_strips[crossing[i][0]][crossing[i][1]] if i in crossing else None
            for i in range(len(current))
        ),
        skipped=skipped,
        vertex_map=vertex_map,
    )
