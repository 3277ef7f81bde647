"""Half-edge arrays of a coarse quad mesh, and the checks that it is a manifold.

:func:`half_edges` is the validation of :class:`grammar_evo.mesh.quadmesh.QuadMesh` (all but
its genus, which needs the mesh's own queries): it builds the arrays with a few numpy passes
and raises the first defect in a fixed order — vertex range, orientation and edges, fans,
connectivity.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain
from typing import NamedTuple

import numpy as np

from grammar_evo.errors import MeshError

Edge = tuple[int, int]
Face = tuple[int, int, int, int]

# slot 4 f + i is the half-edge from corner i of face f to the next corner
_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])


class Topology(NamedTuple):
    """Half-edge arrays over the 4 slots of each face (the pole slot 2 of a pseudo-quad is
    no half-edge): what validation computes and the lazy topological queries read."""

    src: np.ndarray  # slot -> its first vertex
    dst: np.ndarray  # slot -> its second vertex
    prev: np.ndarray  # slot -> the corner of its face before its first vertex
    twin: np.ndarray  # slot -> the opposite half-edge's slot, -1 on the boundary
    rot: np.ndarray  # slot -> the next half-edge out of its first vertex, -1 at a fan's end
    ids: np.ndarray  # the slots that are half-edges, ascending
    boundary: np.ndarray  # the boundary slots, ascending
    degree: np.ndarray  # vertex -> faces around it
    start: np.ndarray  # vertex -> the slot its fan starts from


# up to this many faces plain walks check fans and connectivity faster than array passes
_SMALL = 24


def _walks_cover(t: Topology, m: int) -> bool:
    """Whether each vertex's fan, walked from its start, covers all its faces and a walk
    across edges from face 0 reaches all ``m`` faces; False leaves the culprit to the array
    checks."""
    rot, twin = t.rot.tolist(), t.twin.tolist()
    for h0, degree in zip(t.start.tolist(), t.degree.tolist(), strict=True):
        if not degree:
            return False
        h, covered = rot[h0], 1
        while h >= 0 and h != h0:
            h, covered = rot[h], covered + 1
        if covered != degree:
            return False
    seen, todo = {0}, [0]
    while todo:
        f = todo.pop()
        for g in twin[4 * f : 4 * f + 4]:
            if g >= 0 and g >> 2 not in seen:
                seen.add(g >> 2)
                todo.append(g >> 2)
    return len(seen) == m


def half_edges(faces: Sequence[Face], n: int, check: bool = True) -> Topology:
    """The half-edge arrays of normalised ``faces`` over ``n`` vertices; ``check=False``
    skips the checks, for faces known to make a valid mesh.

    Raises
    ------
    MeshError
        Naming the first defect: no faces, a vertex index out of range, an edge on more than
        two faces or run along twice (inconsistent orientation), a vertex in no face or whose
        faces are not one fan, faces not connected through edges.
    """
    m = len(faces)
    if not check:
        return _arrays(np.fromiter(chain.from_iterable(faces), np.int64, 4 * m).reshape(m, 4), n)
    if not faces:
        raise MeshError("mesh has no faces")
    try:
        f = np.fromiter(chain.from_iterable(faces), dtype=np.int64, count=4 * m)
        # read as unsigned, a negative index is too large as well
        in_range = np.maximum.reduce(f.view(np.uint64)) < n
    except OverflowError:  # an index too large for the array is out of range too
        in_range = False
    if not in_range:
        for fi, face in enumerate(faces):
            for v in face:
                if not 0 <= v < n:
                    raise MeshError(
                        f"face {fi} {face} has vertex index {v} out of range ({n} vertices)"
                    )
    return _arrays(f.reshape(m, 4), n, faces)


def _arrays(f: np.ndarray, n: int, faces: Sequence[Face] | None = None) -> Topology:
    """The half-edge arrays of the (m, 4) face array ``f``, checked unless ``faces`` (the
    same faces, for the error messages) is None."""
    m = len(f)
    pseudo = (f[:, 2] == f[:, 3]).nonzero()[0]
    src, dst, prev = f.ravel(), f[:, _NEXT].ravel(), f[:, _PREV]
    prev[pseudo, 3] = f[pseudo, 1]  # in (a, b, p, p) the corner before p->a is b
    prev = prev.ravel()
    ids = (src != dst).nonzero()[0]
    key = src[ids] * n + dst[ids]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    if faces is not None and np.count_nonzero(sorted_key[1:] == sorted_key[:-1]):
        _raise_edge_defect(faces)
    twin_key = dst[ids] * n + src[ids]
    at = np.minimum(np.searchsorted(sorted_key, twin_key), len(ids) - 1)
    twin = np.full(4 * m, -1, dtype=np.int64)
    twin[ids] = np.where(sorted_key[at] == twin_key, ids[order[at]], -1)
    # the next half-edge out of a vertex is the twin of the one into it in the same face
    rot = twin.reshape(m, 4)[:, _PREV]
    rot[pseudo, 3] = twin[4 * pseudo + 1]
    rot[pseudo, 2] = -1
    rot = rot.ravel()
    boundary = ids[twin[ids] < 0]
    if faces is not None and len(boundary) and np.bincount(src[boundary]).max() > 1:
        seen: set[int] = set()
        for u in src[boundary].tolist():
            if u in seen:
                raise MeshError(f"vertex {u} is non-manifold: several fans of faces meet there")
            seen.add(u)
    degree = np.bincount(src[ids], minlength=n)
    # a fan starts at its boundary half-edge, or else at the vertex's first half-edge
    start = np.full(n, 4 * m, dtype=np.int64)
    np.minimum.at(start, src[ids], ids)
    start[src[boundary]] = boundary
    topology = Topology(src, dst, prev, twin, rot, ids, boundary, degree, start)
    if faces is not None and (m > _SMALL or not _walks_cover(topology, m)):
        _check_fans(topology, n)
        _check_connected(topology, m)
    return topology


def _raise_edge_defect(faces: Sequence[Face]) -> None:
    """Raise for the first half-edge, in face order, that another face also runs along."""
    seen: dict[Edge, int] = {}
    undirected: dict[Edge, list[int]] = {}
    for fi, face in enumerate(faces):
        c = face[:3] if face[2] == face[3] else face
        for i in range(len(c)):
            u, v = c[i], c[(i + 1) % len(c)]
            key = (u, v) if u < v else (v, u)
            undirected.setdefault(key, []).append(fi)
            if (u, v) in seen:
                if len(undirected[key]) > 2:
                    raise MeshError(f"edge {key} is shared by faces {tuple(undirected[key])}")
                raise MeshError(
                    f"inconsistent orientation: faces {seen[(u, v)]} and {fi} "
                    f"both run along edge {u}->{v}"
                )
            seen[(u, v)] = fi


def _check_fans(t: Topology, n: int) -> None:
    """Raise for the first vertex with no face or whose faces are not one fan.

    Linking the end of each boundary fan to its start makes the rotation around the
    vertices a permutation of the half-edges; each vertex is one fan exactly when the
    permutation has one cycle per vertex. Cycles are labelled by their least half-edge by
    doubling the steps (a cycle is no longer than the degree of its vertex).
    """
    step = np.arange(len(t.src))
    step[t.ids] = t.rot[t.ids]
    ends = t.ids[t.rot[t.ids] < 0]
    step[ends] = t.start[t.src[ends]]
    label = np.arange(len(t.src))
    span, longest = 1, int(t.degree.max())
    while span < longest:
        label = np.minimum(label, label[step])
        step = step[step]
        span *= 2
    # every vertex with a face has at least one cycle
    if np.count_nonzero(label[t.ids] == t.ids) == n == np.count_nonzero(t.degree):
        return
    sizes = np.bincount(label[t.ids], minlength=len(t.src))
    for v in range(n):
        if t.degree[v] == 0:
            raise MeshError(f"vertex {v} belongs to no face")
        fan = int(sizes[label[t.start[v]]])
        if fan != t.degree[v]:
            raise MeshError(
                f"vertex {v} is non-manifold: {t.degree[v]} faces touch it but "
                f"only {fan} form a fan"
            )


def _check_connected(t: Topology, m: int) -> None:
    """Raise if the faces are not connected through edges.

    Labels start as the faces themselves; each round, across every edge with two labels,
    the larger label's face takes the smaller, then each face takes its label's label.
    Labels only decrease within a piece, every round changes one until all edges agree,
    and then the label of every face is the least face of its piece.
    """
    inner = t.ids[t.twin[t.ids] > t.ids]
    a, b = inner >> 2, t.twin[inner] >> 2
    label = np.arange(m)
    while True:
        la, lb = label[a], label[b]
        if not np.count_nonzero(la != lb):
            break
        np.minimum.at(label, np.maximum(la, lb), np.minimum(la, lb))
        label = label[label]
    pieces = np.flatnonzero(label == np.arange(m))
    if len(pieces) > 1:
        raise MeshError(
            f"mesh is disconnected: {len(pieces)} pieces (containing faces "
            f"{', '.join(map(str, pieces.tolist()))})"
        )
