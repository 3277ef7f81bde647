"""The moves of the gridshell construction search (:mod:`.gridshell_move_search`): named
symmetric strip additions, each computing its polyedges on the mesh it is applied to.

* grid strips: ``cols(c)`` and ``rows(c)`` — a pair of edge paths from boundary to boundary
  near the lines x = ±c·a or y = ±c·b (shortest paths, deviation from the line penalised);
  ``half_rows(c, r)`` / ``half_cols(c, r)`` — four such paths from the boundary ending in a pole
  at the interior vertex nearest (±r·a, ±c·b) (or (±c·a, ±r·b));
* curvature strips: ``end_bands(θ)`` / ``side_bands(θ)`` — pairs along the boundary over ±θ
  degrees round the ends (or the long sides); ``outer_ring`` — a closed strip along the whole
  boundary; ``inner_ring(r)`` — a closed strip round the faces within the scaled ellipse r;
  ``end_rings(x)`` / ``side_rings(y)`` — closed strips round the faces beyond |x| > x·a (or
  round the flank |y| > y·b, |x| < a/2); ``end_arcs(r)`` / ``side_arcs(r)`` — pairs from a pole
  inside, out to the boundary, along it and back in to a pole; ``diag_poles(φ, r)`` — four
  strips from the boundary at ±φ degrees ending in poles near (±0.7·r·a, ±0.7·r·b).
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Callable

import networkx as nx
import numpy as np

from grammar_evo.mesh.embedding import parametric_ellipse
from grammar_evo.mesh.quadmesh import QuadMesh
from problems.gridshell import SEMI_AXES

A, B = SEMI_AXES
CURVE = parametric_ellipse(A, B)
Polyedges = list[tuple[int, ...]] | None


MOVES: dict[str, Move] = {}  # every move made so far, by name


class Move:
    """A named symmetric addition: ``polyedges(mesh)`` gives its paths (None if it has no
    meaning on that mesh). Moves register themselves in :data:`MOVES`."""

    def __init__(self, name: str, polyedges: Callable[[QuadMesh], Polyedges]):
        self.name = name
        self.polyedges = polyedges
        MOVES[name] = self

    def __repr__(self) -> str:
        return self.name


# ---------------------------------------------------------------- geometric queries
def _angle(p) -> float:
    return math.atan2(p[1] / B, p[0] / A)


def boundary_vertex_at(mesh: QuadMesh, phi: float) -> int:
    """The boundary vertex whose elliptic angle is nearest ``phi``."""
    bv = sorted(mesh.boundary_vertices)
    xy = mesh.vertices[:, :2]
    gap = [abs((_angle(xy[v]) - phi + math.pi) % (2 * math.pi) - math.pi) for v in bv]
    return bv[int(np.argmin(gap))]


def nearest_interior(mesh: QuadMesh, p) -> int | None:
    xy = mesh.vertices[:, :2]
    inner = [v for v in range(mesh.n_vertices) if v not in mesh.boundary_vertices]
    if not inner:
        return None
    return inner[int(np.argmin([np.linalg.norm(xy[v] - np.asarray(p)) for v in inner]))]


def edge_path(
    mesh: QuadMesh, a: int, b: int, penalty=lambda mid: 0.0, boundary_only: bool = False
) -> tuple[int, ...]:
    """Shortest edge path from ``a`` to ``b``: length × (1 + penalty at the edge's middle),
    boundary edges five times dearer unless the path is restricted to them."""
    xy = mesh.vertices[:, :2]
    g = nx.Graph()
    on_boundary = mesh.boundary_edges
    for u, v in on_boundary if boundary_only else mesh.edges:
        weight = float(np.linalg.norm(xy[u] - xy[v])) * (1 + penalty((xy[u] + xy[v]) / 2))
        if not boundary_only and (u, v) in on_boundary:
            weight *= 5.0
        g.add_edge(u, v, weight=weight)
    return tuple(nx.shortest_path(g, a, b, weight="weight"))


def region_loop(mesh: QuadMesh, inside) -> tuple[int, ...] | None:
    """The closed polyedge round the faces whose centroid is ``inside``, when they form a
    disc with one boundary loop; else None."""
    edges = Counter()
    directed = {}
    for c in mesh.cycles:
        if not inside(mesh.vertices[list(c), :2].mean(axis=0)):
            continue
        for i in range(len(c)):
            u, v = c[i], c[(i + 1) % len(c)]
            if u != v:
                e = (min(u, v), max(u, v))
                edges[e] += 1
                directed[e] = (u, v)
    rim = [directed[e] for e, k in edges.items() if k == 1]
    if not rim:
        return None
    following = {}
    for u, v in rim:
        if u in following:
            return None
        following[u] = v
    loop = [rim[0][0]]
    while (w := following.get(loop[-1])) is not None and w != loop[0]:
        loop.append(w)
        if len(loop) > len(rim):
            return None
    if w is None or len(loop) != len(rim):
        return None
    return (*loop, loop[0])


# ---------------------------------------------------------------- moves
SIGNS = (-1, 1)


def outer_ring() -> Move:
    def make(mesh):
        loop = max(mesh.boundaries, key=len)
        return [(*loop, loop[0])]

    return Move("outer_ring", make)


def inner_ring(r: float) -> Move:
    def make(mesh):
        loop = region_loop(mesh, lambda p: (p[0] / A) ** 2 + (p[1] / B) ** 2 < r * r)
        return [loop] if loop else None

    return Move(f"inner_ring({r})", make)


def end_rings(x0: float) -> Move:
    def make(mesh):
        loops = [region_loop(mesh, lambda p, s=s: s * p[0] / A > x0) for s in SIGNS]
        return None if None in loops else loops

    return Move(f"end_rings({x0})", make)


def side_rings(y0: float) -> Move:
    def make(mesh):
        loops = [
            region_loop(mesh, lambda p, s=s: s * p[1] / B > y0 and abs(p[0] / A) < 0.5)
            for s in SIGNS
        ]
        return None if None in loops else loops

    return Move(f"side_rings({y0})", make)


def cols(c: float) -> Move:
    def make(mesh):
        out = []
        for s in SIGNS:
            x, yb = s * c * A, B * math.sqrt(1 - c * c)
            a = boundary_vertex_at(mesh, _angle((x, -yb)))
            b = boundary_vertex_at(mesh, _angle((x, yb)))
            out.append(edge_path(mesh, a, b, lambda m, x=x: 3 * abs(m[0] - x) / A))
        return out

    return Move(f"cols({c})", make)


def rows(c: float) -> Move:
    def make(mesh):
        out = []
        for s in SIGNS:
            y, xb = s * c * B, A * math.sqrt(1 - c * c)
            a = boundary_vertex_at(mesh, _angle((-xb, y)))
            b = boundary_vertex_at(mesh, _angle((xb, y)))
            out.append(edge_path(mesh, a, b, lambda m, y=y: 3 * abs(m[1] - y) / B))
        return out

    return Move(f"rows({c})", make)


def _along_boundary(mesh, base: float, theta: float):
    a = boundary_vertex_at(mesh, base - math.radians(theta))
    b = boundary_vertex_at(mesh, base + math.radians(theta))
    if a == b:
        return None
    mid = boundary_vertex_at(mesh, base)
    first = edge_path(mesh, a, mid, boundary_only=True)
    return first + edge_path(mesh, mid, b, boundary_only=True)[1:]


def end_bands(theta: float) -> Move:
    def make(mesh):
        out = [_along_boundary(mesh, math.pi if s < 0 else 0.0, theta) for s in SIGNS]
        return None if None in out else out

    return Move(f"end_bands({theta})", make)


def side_bands(theta: float) -> Move:
    def make(mesh):
        out = [_along_boundary(mesh, s * math.pi / 2, theta) for s in SIGNS]
        return None if None in out else out

    return Move(f"side_bands({theta})", make)


def diag_poles(phi: float, r: float) -> Move:
    def make(mesh):
        out = []
        for sx, sy in itertools.product(SIGNS, SIGNS):
            a = boundary_vertex_at(
                mesh, math.atan2(sy * math.sin(math.radians(phi)), sx * math.cos(math.radians(phi)))
            )
            p = nearest_interior(mesh, (sx * r * A * 0.7, sy * r * B * 0.7))
            if p is None:
                return None
            out.append(edge_path(mesh, a, p))
        return out

    return Move(f"diag_poles({phi},{r})", make)


def half_rows(c: float, r: float) -> Move:
    def make(mesh):
        out = []
        for sx, sy in itertools.product(SIGNS, SIGNS):
            y, xb = sy * c * B, A * math.sqrt(1 - c * c)
            a = boundary_vertex_at(mesh, _angle((sx * xb, y)))
            p = nearest_interior(mesh, (sx * r * A, y))
            if p is None:
                return None
            out.append(edge_path(mesh, a, p, lambda m, y=y: 3 * abs(m[1] - y) / B))
        return out

    return Move(f"half_rows({c},{r})", make)


def half_cols(c: float, r: float) -> Move:
    def make(mesh):
        out = []
        for sx, sy in itertools.product(SIGNS, SIGNS):
            x, yb = sx * c * A, B * math.sqrt(1 - c * c)
            a = boundary_vertex_at(mesh, _angle((x, sy * yb)))
            p = nearest_interior(mesh, (x, sy * r * B))
            if p is None:
                return None
            out.append(edge_path(mesh, a, p, lambda m, x=x: 3 * abs(m[0] - x) / A))
        return out

    return Move(f"half_cols({c},{r})", make)


def _arc(mesh, start, phi1: float, phi2: float, end):
    """Pole → boundary at ``phi1`` → along the boundary → boundary at ``phi2`` → pole."""
    a, b = nearest_interior(mesh, start), nearest_interior(mesh, end)
    if a is None or b is None or a == b:
        return None
    b1, b2 = boundary_vertex_at(mesh, phi1), boundary_vertex_at(mesh, phi2)
    if b1 == b2:
        return None
    mid = boundary_vertex_at(mesh, (phi1 + phi2) / 2)
    along = (
        edge_path(mesh, b1, mid, boundary_only=True)
        + edge_path(mesh, mid, b2, boundary_only=True)[1:]
    )
    p = edge_path(mesh, a, b1) + along[1:] + edge_path(mesh, b2, b)[1:]
    return p if len(set(zip(p, p[1:], strict=False))) == len(p) - 1 else None


def end_arcs(r: float) -> Move:
    def make(mesh):
        out = []
        for s in SIGNS:
            base = math.pi if s < 0 else 0.0
            out.append(
                _arc(
                    mesh,
                    (s * r * A, 0.3 * B),
                    base - s * math.radians(25),
                    base + s * math.radians(25),
                    (s * r * A, -0.3 * B),
                )
            )
        return None if None in out else out

    return Move(f"end_arcs({r})", make)


def side_arcs(r: float) -> Move:
    def make(mesh):
        out = []
        for s in SIGNS:
            base = s * math.pi / 2
            out.append(
                _arc(
                    mesh,
                    (-0.35 * A, s * r * B),
                    base + s * math.radians(35),
                    base - s * math.radians(35),
                    (0.35 * A, s * r * B),
                )
            )
        return None if None in out else out

    return Move(f"side_arcs({r})", make)


def corner_bands(theta: float) -> Move:
    """Four bands along the boundary, one round each quadrant's 45° point, over ±θ."""

    def make(mesh):
        out = []
        for sx, sy in itertools.product(SIGNS, SIGNS):
            base = math.atan2(sy, sx)
            out.append(_along_boundary(mesh, base, theta))
        return None if None in out else out

    return Move(f"corner_bands({theta})", make)


PAIRS = [
    cols(0.35),
    cols(0.6),
    rows(0.35),
    rows(0.6),
    end_bands(40),
    end_bands(70),
    side_bands(40),
    side_bands(70),
    end_rings(0.45),
    side_rings(0.5),
]
ARCS = [end_arcs(0.35), side_arcs(0.35)]
SINGLES = [outer_ring(), inner_ring(0.3), inner_ring(0.55)]
QUADS = [diag_poles(55, 0.3), diag_poles(35, 0.3), half_rows(0.3, 0.3), half_cols(0.35, 0.3)]
RINGS = [outer_ring(), inner_ring(0.3), inner_ring(0.45), inner_ring(0.55), inner_ring(0.7)]
QUADS_MORE = [*QUADS, corner_bands(20), corner_bands(35)]
