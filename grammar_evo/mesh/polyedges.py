"""Polyedges: vertex paths along mesh edges, the dual of strips.

A polyedge is a tuple of vertex indices, consecutive ones joined by a mesh edge:

* **closed** when its first and last vertices are equal: ``(a, b, c, d, a)`` (the start is
  repeated at the end);
* **open** otherwise. An open end at a boundary vertex is a *boundary end* (the strip added
  along it ends on the boundary); an open end at an interior vertex is a *pole end* (the strip
  ends there in a pseudo-quad). Doubling an end vertex, ``(p, p, b, ...)`` or
  ``(..., b, p, p)``, makes it a pole end wherever ``p`` is, boundary included: the same
  convention as the ``(p, p)`` rung of a strip's pole end and the pseudo-quad ``(a, b, p, p)``;
* a **single vertex** ``(v,)``: what a strip collapses to when all its rungs merge; no strip
  can be added along it.

A polyedge may pass a vertex several times (an addition supports one self-crossing per
vertex) but may not use an edge twice. The one thing the representation cannot say is an open
polyedge with two *boundary* ends at the same vertex: it reads as closed.
"""

from __future__ import annotations

import operator
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

from grammar_evo.errors import PolyedgeError
from grammar_evo.mesh.strips import BOUNDARY, POLE

if TYPE_CHECKING:
    from grammar_evo.mesh.quadmesh import QuadMesh

Polyedge = tuple[int, ...]
PASS, GAP = "pass", -1


@dataclass(frozen=True)
class PolyedgeParts:
    """A polyedge taken apart.

    Attributes
    ----------
    path : tuple of int
        The vertex path without pole markers (a closed one repeats its start at the end).
    closed : bool
    pole_marks : tuple of (bool, bool)
        Whether the start and the end were doubled (explicit pole ends).
    """

    path: Polyedge
    closed: bool
    pole_marks: tuple[bool, bool]

    @property
    def n_edges(self) -> int:
        return len(self.path) - 1

    def encode(self) -> Polyedge:
        """Return the polyedge tuple these parts stand for."""
        p = self.path
        if len(p) > 1:
            if self.pole_marks[0]:
                p = (p[0], *p)
            if self.pole_marks[1]:
                p = (*p, p[-1])
        return p


def parse_polyedge(polyedge: Sequence[int]) -> PolyedgeParts:
    """Take a polyedge apart into path, closedness and pole marks.

    Raises
    ------
    PolyedgeError
        If the polyedge is empty or holds something other than integers.
    """
    try:
        p = tuple(operator.index(v) for v in polyedge)
    except TypeError as err:
        raise PolyedgeError(
            f"a polyedge is a sequence of vertex indices, got {polyedge!r}"
        ) from err
    if not p:
        raise PolyedgeError("empty polyedge: it has no vertex")
    if len(set(p)) == 1:
        return PolyedgeParts((p[0],), False, (False, False))
    start = p[0] == p[1]
    end = p[-1] == p[-2]
    core = p[int(start) : len(p) - int(end)]
    closed = not (start or end) and core[0] == core[-1]
    return PolyedgeParts(core, closed, (start, end))


def is_closed(polyedge: Sequence[int]) -> bool:
    """Return True when the polyedge is closed (its first and last vertices are equal)."""
    return parse_polyedge(polyedge).closed


def polyedge_edges(polyedge: Sequence[int]) -> tuple[tuple[int, int], ...]:
    """Return the edges of the polyedge in order, each as ``(u, v)`` with ``u < v``."""
    p = parse_polyedge(polyedge).path
    return tuple((a, b) if a < b else (b, a) for a, b in pairwise(p))


def polyedge_ends(mesh: QuadMesh, polyedge: Sequence[int]) -> tuple[str, ...]:
    """Return the end conditions ``(start, end)``, each ``"boundary"`` or ``"pole"``; ``()``
    for a closed polyedge or a single vertex."""
    parts = parse_polyedge(polyedge)
    return _ends(mesh, parts)


def _ends(mesh: QuadMesh, parts: PolyedgeParts) -> tuple[str, ...]:
    if parts.closed or len(parts.path) == 1:
        return ()
    bnd = mesh.boundary_vertices
    return tuple(
        POLE if mark or v not in bnd else BOUNDARY
        for v, mark in zip((parts.path[0], parts.path[-1]), parts.pole_marks, strict=True)
    )


def canonical_polyedge(polyedge: Sequence[int]) -> Polyedge:
    """Return the polyedge in a canonical form, to compare polyedges of the same mesh.

    An open polyedge is read in the direction that is lexicographically smaller; a closed one
    also starts at the rotation that makes it smallest. Pole marks stay with their ends.
    """
    parts = parse_polyedge(polyedge)
    if parts.closed:
        cycle = parts.path[:-1]
        n = len(cycle)
        best = min(
            min(cycle[i:] + cycle[:i], (cycle[::-1][i:] + cycle[::-1][:i])) for i in range(n)
        )
        return (*best, best[0])
    p = parts.encode()
    return min(p, p[::-1])


def polyedge_defect(mesh: QuadMesh, polyedge: Sequence[int]) -> str | None:
    """Return why a strip cannot be added along ``polyedge`` in ``mesh``, or None."""
    try:
        check_polyedge(mesh, polyedge)
    except PolyedgeError as err:
        return str(err)
    return None


def check_polyedge(mesh: QuadMesh, polyedge: Sequence[int]) -> PolyedgeParts:
    """Check that a strip can be added along ``polyedge`` and return its parts.

    Raises
    ------
    PolyedgeError
        If the polyedge is not a path of ``mesh`` (see :func:`check_path`), is a single vertex,
        is an open single edge with pole ends at both ends (one degenerate face), or crosses
        itself at a vertex in a way the addition does not support (a visit crossing two
        others there).
    """
    return checked_chords(mesh, polyedge)[0]


def checked_chords(
    mesh: QuadMesh, polyedge: Sequence[int]
) -> tuple[PolyedgeParts, dict[int, list[tuple[str, tuple[int, ...]]]]]:
    """Check ``polyedge`` as :func:`check_polyedge` does; return its parts and its
    :func:`vertex_chords`."""
    parts = check_path(mesh, polyedge)
    p = parts.path
    if len(p) == 1:
        raise PolyedgeError(
            f"polyedge {tuple(polyedge)} is the single vertex {p[0]}: there is "
            "no edge to add a strip along"
        )
    if not parts.closed and len(p) == 2 and _ends(mesh, parts) == (POLE, POLE):
        raise PolyedgeError(
            f"polyedge {tuple(polyedge)} is one edge with pole ends at both "
            "ends: the strip would be a single face with two corners"
        )
    return parts, vertex_chords(mesh, parts, polyedge)


def check_path(
    mesh: QuadMesh, polyedge: Sequence[int], repeated_edges: bool = False
) -> PolyedgeParts:
    """Check that ``polyedge`` is a path of ``mesh`` (a single vertex is one) and return its
    parts; ``repeated_edges`` lets it use an edge more than once.

    Raises
    ------
    PolyedgeError
        If the polyedge is empty, holds something other than integers, names a vertex not in
        the mesh, steps between vertices that are not joined by an edge (a vertex repeated
        other than at an open end included) or uses an edge twice.
    """
    parts = parse_polyedge(polyedge)
    p = parts.path
    n = mesh.n_vertices
    for v in p:
        if not 0 <= v < n:
            raise PolyedgeError(
                f"polyedge {tuple(polyedge)}: vertex {v} is not in the mesh ({n} vertices)"
            )
    he = mesh.halfedges
    used: dict[tuple[int, int], int] = {}
    for i, (a, b) in enumerate(pairwise(p)):
        if a == b:
            raise PolyedgeError(
                f"polyedge {tuple(polyedge)}: vertex {a} is repeated at step {i} "
                "(a vertex is doubled only at an open end, to mark a pole)"
            )
        if (a, b) not in he and (b, a) not in he:
            raise PolyedgeError(
                f"polyedge {tuple(polyedge)}: step {i} ({a}, {b}) is not along a mesh edge"
            )
        key = (a, b) if a < b else (b, a)
        if key in used and not repeated_edges:
            raise PolyedgeError(
                f"polyedge {tuple(polyedge)} uses edge {key} twice (steps {used[key]} and {i})"
            )
        used[key] = i
    return parts


def vertex_chords(
    mesh: QuadMesh, parts: PolyedgeParts, polyedge: Sequence[int] = ()
) -> dict[int, list[tuple[str, tuple[int, ...]]]]:
    """Return, for each vertex of the polyedge, its visits as chords across its fan.

    The fan of a vertex is a circle of slots: neighbour ``j`` at ``2j``, face ``j`` at
    ``2j + 1`` and, for a boundary vertex, the outside (the gap) at ``GAP``. Each visit is
    ``(kind, cut slots)``: ``("pass", (in, out))``, ``("boundary", (end, GAP))`` or
    ``("pole", (end,))``.

    Raises
    ------
    PolyedgeError
        If a chord crosses two or more other chords at a vertex.
    """
    p = parts.path
    bnd = mesh.boundary_vertices
    ends = _ends(mesh, parts)
    slots: dict[int, dict[int, int]] = {}

    def slot(v: int, w: int) -> int:
        table = slots.get(v)
        if table is None:
            table = slots[v] = {u: 2 * j for j, u in enumerate(mesh.vertex_neighbours(v))}
        return table[w]

    chords: dict[int, list[tuple[str, tuple[int, ...]]]] = {}
    if parts.closed:
        m = len(p) - 1
        for i in range(m):
            v = p[i]
            chords.setdefault(v, []).append(
                (PASS, (slot(v, p[i - 1 if i else m - 1]), slot(v, p[i + 1])))
            )
    else:
        for i in range(1, len(p) - 1):
            v = p[i]
            chords.setdefault(v, []).append((PASS, (slot(v, p[i - 1]), slot(v, p[i + 1]))))
        for v, w, kind in ((p[0], p[1], ends[0]), (p[-1], p[-2], ends[1])):
            cut = (slot(v, w), GAP) if kind == BOUNDARY else (slot(v, w),)
            chords.setdefault(v, []).append((kind, cut))
    for v, visits in chords.items():
        if len(visits) > 2:
            _check_crossings(v, visits, 2 * mesh.valence(v) - 1 if v in bnd else 0, polyedge)
    return chords


def _check_crossings(v: int, visits, gap_slot: int, polyedge) -> None:
    full = [_positions(cut, gap_slot) for kind, cut in visits if kind != POLE]
    for i, c in enumerate(full):
        if sum(chords_cross(c, d) for j, d in enumerate(full) if j != i) > 1:
            raise PolyedgeError(
                f"polyedge {tuple(polyedge)} crosses itself more than once at "
                f"vertex {v}: only one crossing per vertex is supported"
            )


def _positions(cut: tuple[int, ...], gap_slot: int) -> tuple[int, int]:
    return tuple(gap_slot if s == GAP else s for s in cut)  # type: ignore[return-value]


def chords_cross(c: tuple[int, int], d: tuple[int, int]) -> bool:
    """Return True when chords ``c`` and ``d`` between distinct circle slots interleave."""
    lo, hi = min(c), max(c)
    return (lo < d[0] < hi) != (lo < d[1] < hi)
