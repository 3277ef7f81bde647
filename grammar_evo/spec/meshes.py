"""Reading a problem's mesh files and the plan geometry the evaluators need from them."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from grammar_evo.errors import ConfigError, MeshError
from grammar_evo.geometry.curves import BoundaryCurve, Ellipse, Polygon, rectangle
from grammar_evo.mesh.embedding import boundary_parameters, largest_loop
from grammar_evo.mesh.io import read_compas_json, read_obj
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.spec.plan_schema import BoundarySpec


def read_mesh(path: str | Path, where: str) -> QuadMesh:
    """Read a COMPAS JSON or OBJ quad mesh, counter-clockwise in plan.

    Raises
    ------
    ConfigError
        Naming ``where`` and the file, if it cannot be read or is not a manifold quad mesh.
    """
    path = Path(path)
    try:
        mesh = read_obj(path) if path.suffix.lower() == ".obj" else read_compas_json(path)
    except MeshError as err:
        raise ConfigError(f"{where}: {err}") from err
    except FileNotFoundError as err:
        raise ConfigError(f"{where}: no such file {path}") from err
    return counter_clockwise(mesh)


def plan_area(mesh: QuadMesh) -> float:
    """The signed plan area of ``mesh`` (positive when its faces run counter-clockwise)."""
    xy = mesh.vertices[:, :2]
    total = 0.0
    for cycle in mesh.cycles:
        p = xy[list(cycle)]
        total += 0.5 * float(
            np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
        )
    return total


def counter_clockwise(mesh: QuadMesh) -> QuadMesh:
    """``mesh`` with every face reversed when they run clockwise in plan (COMPAS meshes come
    either way; the evaluators take counter-clockwise faces)."""
    if plan_area(mesh) >= 0:
        return mesh
    faces = [(b, a, c, d) if c == d else (a, d, c, b) for a, b, c, d in mesh.faces]
    return QuadMesh(mesh.vertices, faces)


def outer_and_holes(mesh: QuadMesh) -> tuple[tuple[int, ...], tuple[tuple[int, ...], ...]]:
    """The outer boundary loop (counter-clockwise) and the inner ones of ``mesh``."""
    loops = mesh.boundaries
    if not loops:
        raise ConfigError("the supermesh has no boundary")
    best, area = largest_loop(mesh.vertices, loops)
    outer = loops[best] if area > 0 else tuple(reversed(loops[best]))
    return outer, tuple(loop for i, loop in enumerate(loops) if i != best)


def boundary_curve(spec: BoundarySpec, mesh: QuadMesh) -> BoundaryCurve:
    """The plan boundary ``spec`` states; ``kind = "mesh"`` takes the outer boundary of
    ``mesh`` (the problem's first input, or its supermesh file) as a polygon through its
    coarse vertices.

    Raises
    ------
    ConfigError
        Naming ``[problem.boundary]``, if the curve cannot be built.
    """
    w = "[problem.boundary]"
    try:
        if spec.kind == "ellipse":
            return Ellipse(*spec.semi_axes, centre=spec.center)
        if spec.kind == "circle":
            return Ellipse(spec.radius, spec.radius, centre=spec.center)
        if spec.kind == "rectangle":
            w_, h = spec.size
            origin = spec.origin if spec.origin is not None else (-w_ / 2, -h / 2)
            return rectangle(w_, h, origin)
        if spec.kind == "polygon":
            points = np.array(spec.points)
            area = 0.5 * np.sum(
                points[:, 0] * np.roll(points[:, 1], -1) - np.roll(points[:, 0], -1) * points[:, 1]
            )
            # either orientation is the same plan outline
            return Polygon(tuple(map(tuple, points[::-1] if area < 0 else points)))
        outer, _ = outer_and_holes(mesh)
        return Polygon(tuple(map(tuple, mesh.vertices[list(outer), :2].tolist())))
    except ConfigError as err:
        raise ConfigError(f"{w} kind = {spec.kind!r}: {err}") from err


def hole_curves(reference: QuadMesh) -> tuple[Polygon, ...]:
    """The inner boundaries of ``reference`` as counter-clockwise polygons."""
    _, holes = outer_and_holes(reference)
    out = []
    for loop in holes:
        xy = reference.vertices[list(loop), :2]
        area = np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
        out.append(Polygon(tuple(map(tuple, (xy[::-1] if area < 0 else xy).tolist()))))
    return tuple(out)


def match_holes(mesh: QuadMesh, holes: Sequence[BoundaryCurve]) -> list[tuple]:
    """Pair each inner loop of ``mesh`` with the hole curve nearest its centroid.

    Raises
    ------
    ConfigError
        If the numbers differ or two loops take the same curve.
    """
    _, loops = outer_and_holes(mesh)
    if len(loops) != len(holes):
        raise ConfigError(f"the supermesh has {len(loops)} inner boundaries, the plan {len(holes)}")
    centres = [
        np.mean(h.point(np.linspace(0, h.length, 64, endpoint=False)), axis=0) for h in holes
    ]
    pairs, taken = [], set()
    for loop in loops:
        c = mesh.vertices[list(loop), :2].mean(axis=0)
        k = int(np.argmin([np.linalg.norm(c - x) for x in centres]))
        if k in taken:
            raise ConfigError(
                f"two inner boundaries of the supermesh are nearest the same hole "
                f"of the plan (hole {k})"
            )
        taken.add(k)
        pairs.append((loop, holes[k]))
    return pairs


def _loop_on_curve(mesh: QuadMesh, loop: tuple[int, ...], curve: BoundaryCurve) -> np.ndarray:
    """Positions of ``loop``'s vertices spread on ``curve``: the vertex nearest each corner on
    it, the others evenly spaced in arc length between (evenly all round without corners)."""
    xy = mesh.vertices[list(loop), :2]
    area = np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
    order = list(loop) if area > 0 else list(reversed(loop))
    xy = mesh.vertices[order, :2]
    anchors: dict[int, float] = {}
    for s in curve.corners:
        v = order[int(np.argmin(np.linalg.norm(xy - curve.point(np.array([s]))[0], axis=1)))]
        if v in anchors:
            raise ConfigError(
                f"[problem] redraw: two corners of a plan curve have the same "
                f"nearest boundary vertex {v}"
            )
        anchors[v] = float(s) / curve.length
    if not anchors:
        anchors[order[0]] = float(curve.project(xy[:1])[0]) / curve.length
    params = boundary_parameters(mesh, tuple(order), anchors)
    out = np.zeros((mesh.n_vertices, 2))
    out[order] = curve.point(params * curve.length)
    return out[list(loop)]


def redraw_on_curves(
    mesh: QuadMesh, outer: BoundaryCurve, holes: Sequence[BoundaryCurve] = ()
) -> QuadMesh:
    """``mesh`` redrawn in plan: each boundary loop on its own curve (the outer one on
    ``outer``, each inner one on the hole curve nearest it; on each, the vertices nearest
    the corners on them and the others evenly spaced between), the interior by Tutte's
    embedding with every loop fixed.

    Raises
    ------
    ConfigError
        If the holes do not match the inner loops, or two corners share a nearest vertex.
    """
    loop, _ = outer_and_holes(mesh)
    n = mesh.n_vertices
    xy = mesh.vertices[:, :2].copy()
    fixed = np.zeros(n, dtype=bool)
    for ring, curve in [(loop, outer), *match_holes(mesh, holes)]:
        xy[list(ring)] = _loop_on_curve(mesh, ring, curve)
        fixed[list(ring)] = True
    e = np.asarray(mesh.edges)
    rows, cols = np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])
    adj = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    lap = (sp.diags(np.asarray(adj.sum(axis=1)).ravel()) - adj).tocsr()
    free = ~fixed
    if free.any():
        solve = spla.factorized(lap[free][:, free].tocsc())
        rhs = -lap[free][:, fixed] @ xy[fixed]
        xy[free] = np.column_stack([solve(rhs[:, 0]), solve(rhs[:, 1])])
    return mesh.with_vertices(np.column_stack([xy, np.zeros(n)]))


def check_holes(
    mesh: QuadMesh, holes: Sequence[BoundaryCurve], tolerance: float, where: str
) -> None:
    """Check that each inner loop of ``mesh`` lies on its hole curve within ``tolerance``.

    Raises
    ------
    ConfigError
        Naming ``where`` and the farthest vertex, if one does not.
    """
    for loop, curve in match_holes(mesh, holes):
        xy = mesh.vertices[list(loop), :2]
        off = np.linalg.norm(curve.point(curve.project(xy)) - xy, axis=1)
        worst = int(np.argmax(off))
        if off[worst] > tolerance:
            raise ConfigError(
                f"{where}: an inner boundary of the supermesh does not fit the "
                f"plan's hole: vertex {loop[worst]} at ({xy[worst, 0]:.3g}, "
                f"{xy[worst, 1]:.3g}) lies {off[worst]:.3g} off it (fit_tolerance "
                f"{tolerance:.3g})"
            )


def fit_tolerance(spec: BoundarySpec, curve: BoundaryCurve) -> float:
    """How far a supermesh boundary vertex may lie off the curve (default 2 % of its length)."""
    return spec.fit_tolerance if spec.fit_tolerance is not None else 0.02 * curve.length


def check_fit(mesh: QuadMesh, curve: BoundaryCurve, tolerance: float, where: str) -> None:
    """Check that the outer boundary of ``mesh`` lies on ``curve`` within ``tolerance``.

    Raises
    ------
    ConfigError
        Naming ``where`` and the farthest vertex, if it does not.
    """
    outer, _ = outer_and_holes(mesh)
    xy = mesh.vertices[list(outer), :2]
    off = np.linalg.norm(curve.point(curve.project(xy)) - xy, axis=1)
    worst = int(np.argmax(off))
    if off[worst] > tolerance:
        v = outer[worst]
        raise ConfigError(
            f"{where}: the supermesh's boundary does not fit the stated plan: "
            f"vertex {v} at ({xy[worst, 0]:.3g}, {xy[worst, 1]:.3g}) lies "
            f"{off[worst]:.3g} off the curve (fit_tolerance {tolerance:.3g})"
        )


def bounding_box(curve: BoundaryCurve) -> tuple[tuple[float, float], tuple[float, float]]:
    """The origin and size of the plan box of ``curve`` (exact for polygons and ellipses)."""
    if isinstance(curve, Polygon):
        xy = np.array(curve.points)
    elif isinstance(curve, Ellipse):
        (cx, cy), a, b = curve.centre, curve.a, curve.b
        xy = np.array([(cx - a, cy - b), (cx + a, cy + b)])
    else:
        xy = curve.point(np.linspace(0.0, curve.length, 721))
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    return (float(lo[0]), float(lo[1])), (float(hi[0] - lo[0]), float(hi[1] - lo[1]))


def inside(curve: BoundaryCurve, point: Sequence[float]) -> bool:
    """Whether the plan ``point`` lies inside the closed ``curve`` (exactly for an ellipse;
    else by the even-odd rule on its own vertices for a polygon, on 720 points of it for
    another curve)."""
    if isinstance(curve, Ellipse):
        (cx, cy), a, b = curve.centre, curve.a, curve.b
        return bool(((point[0] - cx) / a) ** 2 + ((point[1] - cy) / b) ** 2 < 1.0)
    if isinstance(curve, Polygon):
        xy = np.array(curve.points)
    else:
        xy = curve.point(np.linspace(0.0, curve.length, 720, endpoint=False))
    x, y = float(point[0]), float(point[1])
    a, b = xy, np.roll(xy, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (x < at)) % 2)


def check_quads(meshes: Sequence[QuadMesh], where: Sequence[str]) -> None:
    """Check that the meshes have the same number of boundaries (the algebra's premise).

    Raises
    ------
    ConfigError
        Naming the first input that differs from the first.
    """
    n = meshes[0].n_boundaries
    for mesh, name in zip(meshes, where, strict=True):
        if mesh.n_boundaries != n:
            raise ConfigError(
                f"{name} has {mesh.n_boundaries} boundaries, {where[0]} has {n}: "
                "the union needs inputs with the same boundaries"
            )
