"""Replayable grammar rules for building a problem's input meshes.

A rule names its polyedge by plan waypoints rather than vertex indices, so it reads like the
dashed curves of the paper's figures: each waypoint snaps to the nearest vertex and consecutive
waypoints are joined by the shortest edge path (on the boundary only, for rules that run along
it). After every rule the mesh is redrawn on the problem's boundary curve, so later waypoints
stay meaningful.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.tracking import add_strips
from grammar_evo.mesh.embedding import Curve, embed_on_curve
from grammar_evo.mesh.quadmesh import QuadMesh

Point = tuple[float, float]


@dataclass(frozen=True)
class AddStrip:
    """Add a strip along the polyedge through ``waypoints``.

    ``along_boundary`` restricts the path to boundary edges; ``closed`` returns to the first
    waypoint; ``pole_start`` / ``pole_end`` make that end a pole even on the boundary.
    """

    waypoints: tuple[Point, ...]
    along_boundary: bool = False
    closed: bool = False
    pole_start: bool = False
    pole_end: bool = False
    label: str = ""


@dataclass(frozen=True)
class DeleteStrip:
    """Delete the strip whose faces' centroids pass nearest to ``through`` (a plan point),
    crossing the face there in the direction closest to ``direction``."""

    through: Point
    direction: Point
    label: str = ""


@dataclass(frozen=True)
class AddStrips:
    """Several additions whose polyedges are all read on the same mesh (e.g. a symmetric
    pair), applied in sequence with the remaining polyedges updated after each."""

    additions: tuple[AddStrip, ...]
    label: str = ""


Rule = AddStrip | AddStrips | DeleteStrip


def nearest_vertex(mesh: QuadMesh, point: Sequence[float]) -> int:
    return int(np.argmin(np.linalg.norm(mesh.vertices[:, :2] - np.asarray(point), axis=1)))


def _edge_graph(mesh: QuadMesh, boundary_only: bool) -> nx.Graph:
    xyz = mesh.vertices
    edges = mesh.boundary_edges if boundary_only else mesh.edges
    g = nx.Graph()
    for u, v in edges:
        g.add_edge(u, v, length=float(np.linalg.norm(xyz[u] - xyz[v])))
    return g


def waypoint_polyedge(mesh: QuadMesh, rule: AddStrip) -> tuple[int, ...]:
    """The vertex path of an addition rule in ``mesh``.

    Raises
    ------
    PolyedgeError
        If two waypoints snap to the same vertex or cannot be joined.
    """
    stops = [nearest_vertex(mesh, p) for p in rule.waypoints]
    if rule.closed:
        stops.append(stops[0])
    g = _edge_graph(mesh, rule.along_boundary)
    path = [stops[0]]
    used: set[frozenset[int]] = set()
    for a, b in zip(stops, stops[1:], strict=False):
        if a == b:
            raise PolyedgeError(f"rule {rule.label!r}: waypoints snap twice to vertex {a}")
        h = g.copy()
        h.remove_edges_from(tuple(e) for e in used if h.has_edge(*tuple(e)))
        try:
            leg = nx.shortest_path(h, a, b, weight="length")
        except (nx.NetworkXNoPath, nx.NodeNotFound) as err:
            raise PolyedgeError(f"rule {rule.label!r}: no edge path from {a} to {b}") from err
        used.update(frozenset(e) for e in zip(leg, leg[1:], strict=False))
        path.extend(leg[1:])
    if rule.pole_start:
        path.insert(0, path[0])
    if rule.pole_end:
        path.append(path[-1])
    return tuple(path)


def strip_through(mesh: QuadMesh, rule: DeleteStrip) -> int:
    """The strip a deletion rule names."""
    xyz = mesh.vertices[:, :2]
    centroids = np.array([xyz[list(c)].mean(axis=0) for c in mesh.cycles])
    face = int(np.argmin(np.linalg.norm(centroids - np.asarray(rule.through), axis=1)))
    f = mesh.faces[face]
    d = np.asarray(rule.direction, dtype=float)
    best = None
    for direction in (0, 1):
        # the strip of direction k runs from the rung at k to the rung at k + 2
        start = xyz[[f[direction], f[direction + 1]]].mean(axis=0)
        end = xyz[[f[(direction + 2) % 4], f[(direction + 3) % 4]]].mean(axis=0)
        run = end - start
        score = abs(float(run @ d)) / (np.linalg.norm(run) * np.linalg.norm(d) + 1e-12)
        if best is None or score > best[0]:
            best = (score, direction)
    return mesh.strips.face_strips[face][best[1]]


def apply_rules(
    mesh: QuadMesh, rules: Sequence[Rule], curve: Curve, anchors_of=None
) -> tuple[QuadMesh, list[tuple[int, ...]]]:
    """Apply rules in order, redrawing on ``curve`` after each; return the mesh and the
    polyedge (or deleted strip) of each rule.

    ``anchors_of(mesh)`` may give boundary vertices pinned at curve parameters (square
    corners).
    """
    record: list[tuple[int, ...]] = []
    for rule in rules:
        if isinstance(rule, AddStrip):
            polyedge = waypoint_polyedge(mesh, rule)
            mesh = add_strip(mesh, polyedge).mesh
            record.append(polyedge)
        elif isinstance(rule, AddStrips):
            polyedges = [waypoint_polyedge(mesh, r) for r in rule.additions]
            result = add_strips(mesh, polyedges, longest_first=False)
            if result.skipped:
                raise PolyedgeError(f"rule {rule.label!r}: additions skipped {result.skipped}")
            mesh = result.mesh
            record.extend(polyedges)
        else:
            strip = strip_through(mesh, rule)
            deletion = delete_strips(mesh, [strip])
            if not deletion.keeps_topology:
                raise PolyedgeError(
                    f"rule {rule.label!r}: deleting strip {strip} is invalid "
                    f"({deletion.reason or 'topology changes'})"
                )
            mesh = deletion.mesh
            record.append((strip,))
        mesh = embed_on_curve(mesh, curve, anchors_of(mesh) if anchors_of else None)
    return mesh, record
