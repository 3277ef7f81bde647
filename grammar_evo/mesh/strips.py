"""Strips: maximal chains of faces linked through opposite edges.

In a quad ``(a, b, c, d)`` the edges at positions 0 and 2, ``(a, b)`` and ``(c, d)``, are
opposite, and so are those at positions 1 and 3. In a pseudo-quad ``(a, b, p, p)`` the edge
``(a, b)`` is opposite the degenerate ``(p, p)``, where a strip ends at the pole, and ``(b, p)``
is opposite ``(p, a)``, where a strip turns around the pole.

A strip crosses each of its faces in a *direction*, 0 (positions 0 and 2) or 1 (positions 1 and
3); a self-crossing strip crosses a face in both. Rungs are oriented so that their first vertices
form the strip's left side and their second vertices its right side.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

if TYPE_CHECKING:
    from grammar_evo.mesh.quadmesh import QuadMesh

Edge = tuple[int, int]

BOUNDARY = "boundary"
POLE = "pole"


@dataclass(frozen=True)
class Strip:
    """One strip.

    Attributes
    ----------
    faces : tuple of int
        Faces in order along the strip (a face appears twice where the strip crosses itself).
    directions : tuple of int
        The direction (0 or 1) in which each face is crossed.
    rungs : tuple of (int, int)
        Oriented rungs (left, right); ``len(faces) + 1`` for an open strip, ``len(faces)`` for
        a closed one (rung i enters face i). A rung ``(p, p)`` is a pole end.
    closed : bool
    ends : tuple of str
        ``("boundary" | "pole", ...)`` at the start and the end; empty for a closed strip.
    """

    faces: tuple[int, ...]
    directions: tuple[int, ...]
    rungs: tuple[Edge, ...]
    closed: bool
    ends: tuple[str, ...]

    @property
    def crossings(self) -> tuple[tuple[int, int], ...]:
        """``(face, direction)`` pairs of the strip."""
        return tuple(zip(self.faces, self.directions, strict=True))

    @property
    def is_self_crossing(self) -> bool:
        return len(set(self.faces)) < len(self.faces)

    @property
    def sides(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """Left and right side polyedges (vertex paths; repeated vertices around a pole
        collapsed; for a closed strip the path is cyclic and does not repeat its start)."""
        return (_collapse([r[0] for r in self.rungs]), _collapse([r[1] for r in self.rungs]))


def _collapse(path: list[int]) -> tuple[int, ...]:
    out = [v for i, v in enumerate(path) if i == 0 or v != path[i - 1]]
    return tuple(out)


@dataclass(frozen=True)
class StripStructure:
    """The strips of a mesh and the maps from faces and edges to them.

    Attributes
    ----------
    strips : tuple of Strip
    face_strips : tuple of (int, int)
        For each face, the strip crossing it in direction 0 and in direction 1.
    edge_strip : dict
        Undirected edge ``(u, v)``, ``u < v`` → the strip of which it is a rung.
    """

    strips: tuple[Strip, ...]
    face_strips: tuple[tuple[int, int], ...]
    edge_strip: dict[Edge, int]

    def __len__(self) -> int:
        return len(self.strips)

    def __getitem__(self, i: int) -> Strip:
        return self.strips[i]

    def __iter__(self):
        return iter(self.strips)

    @cached_property
    def face_strip_array(self) -> np.ndarray:
        """``face_strips`` as an (n_faces, 2) array."""
        return np.array(self.face_strips, dtype=np.int64).reshape(-1, 2)


def _walk(faces, twin: list[int], face: int, pos: int, start: tuple[int, int]):
    """Walk from ``face`` entered through edge position ``pos`` until a boundary, a pole or
    back to ``start`` (face, direction); return (faces, directions, exit rungs, end).
    ``twin`` maps the half-edge slot ``4 face + position`` to the opposite one's, -1 on the
    boundary."""
    crossed, directions, rungs = [], [], []
    start_face, start_direction = start
    limit = 2 * len(faces)
    while True:
        crossed.append(face)
        directions.append(pos & 1)
        f = faces[face]
        exit_pos = (pos + 2) & 3
        x, y = f[exit_pos], f[(pos + 3) & 3]
        rungs.append((y, x))
        if x == y:
            return crossed, directions, rungs, POLE
        slot = twin[4 * face + exit_pos]
        if slot < 0:
            return crossed, directions, rungs, BOUNDARY
        face, pos = slot >> 2, slot & 3
        if face == start_face and pos & 1 == start_direction:
            return crossed, directions, rungs, None
        if len(crossed) > limit:
            raise RuntimeError("strip walk did not terminate")  # unreachable on a valid mesh


def find_strips(mesh: QuadMesh) -> StripStructure:
    """Return the strip structure of ``mesh``.

    Strips are numbered in order of their first (face, direction): a guarantee the rules rely
    on, since faces appended to a mesh leave the numbers of the strips of earlier faces alone.

    Examples
    --------
    >>> sorted(len(strip.faces) for strip in ge.find_strips(ge.grid(3, 2)).strips)
    [2, 2, 2, 3, 3]
    """
    faces = mesh.faces
    twin = mesh._topology.twin.tolist()
    owner = [-1] * (2 * len(faces))  # 2 face + direction -> strip
    strips: list[Strip] = []
    for f0 in range(len(faces)):
        for d in (0, 1):
            if owner[2 * f0 + d] >= 0:
                continue
            face = faces[f0]
            entry = (face[d], face[d + 1])
            crossed, directions, rungs, end = _walk(faces, twin, f0, d, (f0, d))
            if end is None:
                rungs = [entry, *rungs[:-1]]
                ends: tuple[str, ...] = ()
            else:
                back, back_directions, back_rungs, start_end = _walk(
                    faces, twin, f0, d + 2, (f0, d)
                )
                crossed = back[:0:-1] + crossed
                directions = back_directions[:0:-1] + directions
                rungs = [(b, a) for (a, b) in reversed(back_rungs)] + rungs
                ends = (start_end, end)
            index = len(strips)
            for f, direction in zip(crossed, directions, strict=True):
                owner[2 * f + direction] = index
            strips.append(
                Strip(
                    faces=tuple(crossed),
                    directions=tuple(directions),
                    rungs=tuple(rungs),
                    closed=end is None,
                    ends=ends,
                )
            )
    face_strips = tuple(zip(owner[0::2], owner[1::2], strict=True))
    edge_strip: dict[Edge, int] = {}
    for s, strip in enumerate(strips):
        for a, b in strip.rungs:
            if a != b:
                edge_strip[(a, b) if a < b else (b, a)] = s
    return StripStructure(tuple(strips), face_strips, edge_strip)


def strip_graph(mesh: QuadMesh) -> nx.MultiGraph:
    """Return the strip graph: a node per strip, an edge per face between its two strips
    (a self-loop where a strip crosses itself), with the face as edge attribute ``face``."""
    structure = mesh.strips
    g = nx.MultiGraph()
    g.add_nodes_from(range(len(structure)))
    for f, (s0, s1) in enumerate(structure.face_strips):
        g.add_edge(s0, s1, face=f)
    return g
