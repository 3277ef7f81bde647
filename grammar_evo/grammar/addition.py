"""The strip addition rule: cut the mesh along a polyedge and insert a row of quads.

Around each vertex ``v`` of the polyedge the fan of faces is a circle of slots (see
:func:`grammar_evo.mesh.polyedges.vertex_chords`); every visit of the polyedge draws a chord across
it: a pass from the edge it arrives by to the edge it leaves by, a boundary end from its edge to
the outside, a pole end from its edge into the middle (no cut). The chords split the fan into
regions and each region becomes a copy of ``v`` holding the faces of that region. The new quad
along an edge ``(u, w)`` joins the copies on either side of it at both ends; where two chords
cross at a vertex, a new face joins the four regions around the crossing and the strip crosses
itself there. A pole end is not split: its quad degenerates into a pseudo-quad ``(a, b, p, p)``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from itertools import pairwise

import numpy as np

from grammar_evo.errors import MeshError, PolyedgeError
from grammar_evo.mesh.polyedges import GAP, Polyedge, checked_chords, chords_cross
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.strips import BOUNDARY, POLE
from grammar_evo.mesh.unionfind import least_members

# a copy moves OFFSET of half an edge length: new strips are a third as wide as their
# neighbours on a regular grid
OFFSET = 1.0 / 3.0


@dataclass(frozen=True)
class Addition:
    """The result of :func:`add_strip`.

    Attributes
    ----------
    mesh : QuadMesh
        The new mesh. Old faces keep their indices and corner order; the new faces follow.
    source : QuadMesh
        The mesh the strip was added to.
    polyedge : tuple of int
        The polyedge used, as given.
    vertex_map : dict
        Old vertex → its copies in the new mesh: ``(v,)`` for a vertex off the polyedge or a
        pole end, two copies where the polyedge passes or ends on the boundary, more where it
        passes several times. The first copy keeps the old index.
    origin : tuple of int
        New vertex → the old vertex it is a copy of.
    new_faces : tuple of int
        The faces of the new strip: one per polyedge edge in order, then one per
        self-crossing.
    crossing : tuple of (int, int)
        ``(face, direction)`` of a face of the new strip: faces keep their indices and corner
        order through later additions, so this finds the strip again in a later mesh.
    strip : int
        Index of the new strip in ``mesh.strips`` (computed on first use).
    """

    mesh: QuadMesh
    source: QuadMesh = field(repr=False)
    polyedge: Polyedge
    vertex_map: dict[int, tuple[int, ...]] = field(repr=False)
    origin: tuple[int, ...] = field(repr=False)
    new_faces: tuple[int, ...]
    crossing: tuple[int, int] = field(repr=False)

    @cached_property
    def strip(self) -> int:
        """Index of the new strip in ``mesh.strips``."""
        face, direction = self.crossing
        return self.mesh.strips.face_strips[face][direction]


def add_strip(mesh: QuadMesh, polyedge: Sequence[int]) -> Addition:
    """Add a strip along ``polyedge`` (see :mod:`grammar_evo.mesh.polyedges` for the convention).

    Open polyedges end on the boundary (both copies of the end vertex lie on it) or at a pole
    (an interior or doubled end: the last face is a pseudo-quad there); polyedges along the
    boundary add the strip outside; closed polyedges add a closed strip; a polyedge passing a
    vertex twice crosses itself there when its two passes cross, and touches itself when they
    do not. Copies are placed so that the result can be drawn as it is: a copy now inside moves
    along the bisector of its sector of the fan by a sixth of the sector's shortest edge (one
    outside the old boundary moves outwards the same way); copies still on the boundary stay,
    except that at a boundary end the two sides of the last rung slide apart along the
    boundary; pole ends and vertices off the polyedge do not move.

    Returns
    -------
    Addition
        The new mesh, the vertex maps, the new faces and the new strip.

    Raises
    ------
    PolyedgeError
        If the polyedge is not valid for an addition (see
        :func:`grammar_evo.mesh.polyedges.check_polyedge`).

    Examples
    --------
    >>> mesh = ge.grid(2, 1)  # vertices 2 and 3 end the edge between its two quads
    >>> result = ge.add_strip(mesh, [2, 3])
    >>> result.mesh.n_faces, ge.is_isomorphic(result.mesh, ge.grid(3, 1))
    (3, True)
    """
    parts, chords = checked_chords(mesh, polyedge)
    n = mesh.n_vertices
    bnd = mesh.boundary_vertices
    splits = {v: _split(mesh.valence(v), v in bnd, visits) for v, visits in chords.items()}
    ids = _copy_ids(n, splits)
    faces = _reattached_faces(mesh, splits, ids)
    first_new = len(faces)
    quads, direction = _strip_quads(parts.path, _cut_sides(mesh, splits, ids))
    faces += quads
    faces += [tuple(ids[v][k] for k in q) for v, split in splits.items() for q in split.crossings]
    origin = (*range(n), *(v for v, row in ids.items() for i in row if i != v))
    xyz = mesh.vertices[list(origin)]  # every copy starts where its vertex is
    coords = mesh.vertices.tolist()
    for v, visits in chords.items():
        for c, p in _copy_positions(mesh, coords, v, visits, splits[v], ids[v]).items():
            xyz[c] = p
    try:
        new_mesh = QuadMesh(xyz, faces)
    except MeshError as err:  # a gap in the case analysis of _split, never expected
        raise PolyedgeError(
            f"adding a strip along {tuple(polyedge)} gave an invalid mesh: {err}"
        ) from err
    return Addition(
        mesh=new_mesh,
        source=mesh,
        polyedge=tuple(int(v) for v in polyedge),
        vertex_map={v: (v, *(i for i in ids[v] if i != v)) if v in ids else (v,) for v in range(n)},
        origin=origin,
        new_faces=tuple(range(first_new, len(faces))),
        crossing=(first_new, direction),
    )


def _copy_ids(n: int, splits: dict[int, _Split]) -> dict[int, tuple[int, ...]]:
    """Vertex of each region of each split vertex: the primary region keeps the vertex, the
    others get new indices from ``n`` on, vertex by vertex, region by region."""
    out = {}
    for v, split in splits.items():
        row = []
        for k in range(len(split.region_faces)):
            row.append(v if k == split.primary else n)
            n += k != split.primary
        out[v] = tuple(row)
    return out


def _reattached_faces(
    mesh: QuadMesh, splits: dict[int, _Split], ids: dict[int, tuple[int, ...]]
) -> list[tuple[int, ...]]:
    """The old faces, each corner at a split vertex replaced by the copy of its region."""
    faces = list(mesh.faces)
    corners: dict[int, dict[int, int]] = {}  # face -> {old corner: new vertex}
    for v, split in splits.items():
        fan = mesh.vertex_faces(v)
        for j, k in enumerate(split.face_region):
            if k != split.primary:
                corners.setdefault(fan[j], {})[v] = ids[v][k]
    for f, repl in corners.items():
        faces[f] = tuple(repl.get(c, c) for c in faces[f])
    return faces


def _cut_sides(
    mesh: QuadMesh, splits: dict[int, _Split], ids: dict[int, tuple[int, ...]]
) -> dict[int, dict[int, tuple[int, int]]]:
    """For each split vertex and each neighbour the polyedge runs to, the copies before and
    after that edge (counter-clockwise)."""
    out = {}
    for v, split in splits.items():
        nbrs, row = mesh.vertex_neighbours(v), ids[v]
        out[v] = {nbrs[s // 2]: (row[b], row[a]) for s, (b, a) in split.cut_sides.items()}
    return out


def _strip_quads(
    path: Sequence[int], sides: dict[int, dict[int, tuple[int, int]]]
) -> tuple[list[tuple[int, int, int, int]], int]:
    """The faces of the new strip, one per polyedge edge, and the direction in which the strip
    crosses the first: a pseudo-quad where an end vertex has a single copy (a pole end)."""
    quads = []
    directions = []
    for u, w in pairwise(path):
        u_right, u_left = sides[u][w]
        w_left, w_right = sides[w][u]
        if u_right == u_left:
            quads.append((w_right, w_left, u_left, u_left))
            directions.append(0)
        elif w_right == w_left:
            quads.append((u_left, u_right, w_right, w_right))
            directions.append(0)
        else:
            quads.append((u_right, w_right, w_left, u_left))
            directions.append(1)
    return quads, directions[0]


def _copy_positions(
    mesh: QuadMesh, coords: list, v: int, visits, split: _Split, row: tuple[int, ...]
) -> dict[int, object]:
    """Where the copies of ``v`` go (those that move): copies still on the boundary stay, to
    keep the outline, but where the strip ends on the boundary the two sides of its last rung
    slide apart along it (unless the strip lies outside there); copies now inside move into
    their sector (:func:`_sector_positions`)."""
    if len(row) == 1:
        return {}
    xyz = mesh.vertices
    offsets = _sector_positions(mesh, coords, v, split)
    slide = any(kind == BOUNDARY for kind, _ in visits) and all(split.region_faces)
    if slide:  # as far as a sixth of the shortest edge at v, so no face flips
        spokes = xyz[list(mesh.vertex_neighbours(v))] - xyz[v]
        lengths = np.linalg.norm(spokes, axis=1)
        reach = 0.5 * OFFSET * lengths.min()
    out: dict[int, object] = {}
    for k, rims in enumerate(split.region_rims):
        if len(rims) == 1 and slide and lengths[rims[0]] > 0:
            j = rims[0]
            out[row[k]] = xyz[v] + reach / lengths[j] * spokes[j]
        elif not rims and k in offsets:
            out[row[k]] = offsets[k]
    return out


def _sector_positions(
    mesh: QuadMesh, coords: list, v: int, split: _Split
) -> dict[int, tuple[float, float, float]]:
    """Positions of the copies of ``v`` whose region is one sector of its fan: moved along the
    bisector of the sector in the tangent plane, so that rungs cross the polyedge however
    skewed the faces are, over a third of half the shortest edge of the sector (so thin faces
    do not flip). A region of several sectors (where the polyedge touches itself) is left out.
    Plain floats: the fans are a handful of edges, where numpy calls cost more than the maths.
    """
    px, py, pz = coords[v]
    nbrs = mesh.vertex_neighbours(v)
    k = len(nbrs)
    spokes = [(coords[w][0] - px, coords[w][1] - py, coords[w][2] - pz) for w in nbrs]
    turns = k - 1 if v in mesh.boundary_vertices else k
    nx = ny = nz = 0.0
    for j in range(turns):
        (ax, ay, az), (bx, by, bz) = spokes[j], spokes[(j + 1) % k]
        nx, ny, nz = nx + ay * bz - az * by, ny + az * bx - ax * bz, nz + ax * by - ay * bx
    norm = math.sqrt(nx * nx + ny * ny + nz * nz) or 1.0
    nx, ny, nz = nx / norm, ny / norm, nz / norm
    ax, ay, az = spokes[0]
    d = ax * nx + ay * ny + az * nz
    e1 = (ax - d * nx, ay - d * ny, az - d * nz)
    norm = math.sqrt(e1[0] ** 2 + e1[1] ** 2 + e1[2] ** 2) or 1.0
    e1 = (e1[0] / norm, e1[1] / norm, e1[2] / norm)
    e2 = (ny * e1[2] - nz * e1[1], nz * e1[0] - nx * e1[2], nx * e1[1] - ny * e1[0])
    tau = 2 * math.pi
    psi = [
        math.atan2(x * e2[0] + y * e2[1] + z * e2[2], x * e1[0] + y * e1[1] + z * e1[2]) % tau
        for x, y, z in spokes
    ]
    lengths = [math.sqrt(x * x + y * y + z * z) for x, y, z in spokes]
    cuts = split.cuts
    r = len(cuts)

    def angle(slot: int) -> float:
        if slot % 2 == 0:
            return psi[slot // 2]
        return psi[k - 1] + ((psi[0] - psi[k - 1]) % tau) / 2  # the middle of the outside

    out = {}
    for region, arcs in enumerate(split.region_arcs):
        if len(arcs) == r:
            continue
        first = next(i for i in arcs if (i - 1) % r not in arcs)
        run = len(arcs)
        if any((first + t) % r not in arcs for t in range(run)):
            continue  # several sectors
        start, end = cuts[first], cuts[(first + run) % r]
        a = angle(start)
        mid = a + ((angle(end) - a) % tau) / 2
        width = (end - start) % (2 * k)
        size = (
            0.5 * OFFSET * min(lengths[j] for j in range(k) if (2 * j - start) % (2 * k) <= width)
        )
        c, s = size * math.cos(mid), size * math.sin(mid)
        out[region] = (
            px + c * e1[0] + s * e2[0],
            py + c * e1[1] + s * e2[1],
            pz + c * e1[2] + s * e2[2],
        )
    return out


@dataclass(frozen=True)
class _Split:
    """How the chords of one vertex split its fan (indices are region numbers)."""

    cuts: list[int]  # fan slots where the chords cut, in order; arc i runs from cut i
    region_arcs: list[list[int]]  # region -> its arcs
    region_faces: list[list[int]]  # region -> fan positions of its faces
    face_region: list[int]  # fan position of a face -> region
    region_rims: list[list[int]]  # region -> fan positions of its uncut boundary edges
    cut_sides: dict[int, tuple[int, int]]  # neighbour slot -> (region before, region after)
    crossings: list[tuple[int, int, int, int]]  # CCW regions around each crossing
    primary: int  # the region that keeps the vertex index


def _split(valence: int, on_boundary: bool, visits) -> _Split:
    """Split the fan of a vertex of ``valence`` by the chords of its ``visits`` (see
    :func:`grammar_evo.mesh.polyedges.vertex_chords`): the arcs between consecutive cuts that
    no chord separates form one region."""
    gap = 2 * valence - 1
    cuts = sorted(
        {gap if s == GAP else s for _, cut in visits for s in cut}
        | ({gap} if on_boundary else set())
    )
    pairs, crossing_arcs = _joined_arcs(cuts, gap, on_boundary, visits)
    classes = least_members(len(cuts), pairs)
    number = {c: k for k, c in enumerate(sorted(set(classes)))}
    region = [number[c] for c in classes]  # arc -> region, in order of their first arcs
    return _regions(cuts, region, valence, on_boundary, crossing_arcs)


def _joined_arcs(
    cuts: list[int], gap: int, on_boundary: bool, visits
) -> tuple[list[tuple[int, int]], list[tuple[int, int, int, int]]]:
    """The pairs of arcs (arc i runs from cut i) in one region, and the four arcs, counter-
    clockwise, around each crossing of two chords."""
    r = len(cuts)
    after = {s: i for i, s in enumerate(cuts)}

    def before(s: int) -> int:
        return (after[s] - 1) % r

    pairs = [(before(cut[0]), after[cut[0]]) for kind, cut in visits if kind == POLE]
    if on_boundary and not any(kind == BOUNDARY for kind, _ in visits):
        pairs.append((before(gap), after[gap]))  # the outside is not a cut: one region across
    full = [tuple(gap if s == GAP else s for s in cut) for kind, cut in visits if kind != POLE]
    crossed = _crossed(full)
    crossing_arcs = []
    for i, (x, y) in enumerate(full):
        if i not in crossed:  # the chord joins the arcs on either side of it across the fan
            pairs += [(before(x), after[y]), (after[x], before(y))]
        elif crossed[i] > i:
            x2, y2 = full[crossed[i]]
            if not (x2 - x) % (gap + 1) < (y - x) % (gap + 1):
                x2, y2 = y2, x2  # so that x, x2, y, y2 run counter-clockwise
            pairs += [
                (before(x), after[y2]),
                (after[x], before(x2)),
                (after[x2], before(y)),
                (after[y], before(y2)),
            ]
            crossing_arcs.append((before(x), after[x], after[x2], after[y]))
    return pairs, crossing_arcs


def _crossed(chords: list[tuple[int, ...]]) -> dict[int, int]:
    """Chord → the chord it crosses (each crosses at most one: vertex_chords checks it)."""
    out = {}
    for i, c in enumerate(chords):
        for j in range(i + 1, len(chords)):
            if chords_cross(c, chords[j]):
                out[i], out[j] = j, i
    return out


def _regions(
    cuts: list[int],
    region: list[int],
    valence: int,
    on_boundary: bool,
    crossing_arcs: list[tuple[int, int, int, int]],
) -> _Split:
    """The split of a fan whose arcs lie in the given regions."""
    r = len(cuts)
    n_regions = max(region) + 1

    def region_at(slot: int) -> int:
        return region[(bisect_right(cuts, slot) - 1) % r]

    n_faces = valence - 1 if on_boundary else valence
    face_region = [region_at(2 * j + 1) for j in range(n_faces)]
    region_faces: list[list[int]] = [[] for _ in range(n_regions)]
    for j, k in enumerate(face_region):
        region_faces[k].append(j)
    region_rims: list[list[int]] = [[] for _ in range(n_regions)]
    if on_boundary:
        cut = set(cuts)
        for j in sorted({0, valence - 1}):
            if 2 * j not in cut:
                region_rims[region_at(2 * j)].append(j)
    region_arcs: list[list[int]] = [[] for _ in range(n_regions)]
    for a, k in enumerate(region):
        region_arcs[k].append(a)
    return _Split(
        cuts=cuts,
        region_arcs=region_arcs,
        region_faces=region_faces,
        region_rims=region_rims,
        face_region=face_region,
        # neighbour slots are even, the gap is odd; arc i starts at cut i
        cut_sides={s: (region[(i - 1) % r], region[i]) for i, s in enumerate(cuts) if s % 2 == 0},
        crossings=[tuple(region[a] for a in q) for q in crossing_arcs],  # type: ignore[misc]
        primary=max(range(n_regions), key=lambda k: (len(region_faces[k]), -k)),
    )
