"""The pillow gridshell (the paper's section 3.2): combination of two designs.

A 10 m square patch, 2 m high, pinned at its four corners, under a surface load and a central
point load. Both input designs start from the same regular 2 × 2 grid on the square:

* the common (cyan) strip: a ring along the whole boundary, added to both designs first, since
  the two heuristic designs share no strip structure of their own;
* design A, a pole at the centre (many load paths from the point load): four strips from the
  middles of the sides to the centre, each ending there in a pseudo-quad;
* design B, a pole at each corner (many load paths to the supports): eight strips, two per
  corner, each from the middle of a side along the grid's edge to the corner, ending there in a
  pseudo-quad.

The intersection submesh and the union supermesh are then computed with the similarity algebra
(:func:`grammar_evo.algebra.union`), not by hand; the supermesh's strips are grouped under the
problem's twofold symmetry (mirrors about both axes). After every rule the mesh is redrawn with
its boundary on the square (corners pinned) and interior vertices by Tutte's embedding.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from grammar_evo.grammar.rules import AddStrip, AddStrips, apply_rules
from grammar_evo.mesh.embedding import embed_on_curve, outer_boundary, parametric_square
from grammar_evo.mesh.primitives import grid
from grammar_evo.mesh.quadmesh import QuadMesh

SIDE = 10.0
HEIGHT = 2.0
CORNERS = ((-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0))
OBJECTIVES = ("L", "E_M", "E_P")

RING = AddStrip(CORNERS, along_boundary=True, closed=True, label="common ring")

CENTRE_POLE = AddStrips(
    tuple(
        AddStrip(((x, y), (x / 2, y / 2), (0.0, 0.0)), label=f"radial from ({x:g}, {y:g})")
        for x, y in ((0.0, -5.0), (0.0, 5.0), (-5.0, 0.0), (5.0, 0.0))
    ),
    label="design A: strips ending at a pole at the centre",
)


def _corner_strips() -> AddStrips:
    rules = []
    for sx in (1.0, -1.0):
        for sy in (1.0, -1.0):
            corner = (-5.0 * sx, -5.0 * sy)
            inner = (-2.5 * sx, -2.5 * sy)
            # one strip from the bottom (or top) side, one from the left (or right) side
            rules.append(
                AddStrip(
                    ((0.0, -5.0 * sy), (0.0, -2.5 * sy), inner, corner),
                    pole_end=True,
                    label=f"to corner {corner} from the side y",
                )
            )
            rules.append(
                AddStrip(
                    ((-5.0 * sx, 0.0), (-2.5 * sx, 0.0), inner, corner),
                    pole_end=True,
                    label=f"to corner {corner} from the side x",
                )
            )
    return AddStrips(tuple(rules), label="design B: strips ending at poles at the corners")


CORNER_POLES = _corner_strips()


def square_anchors(mesh: QuadMesh) -> dict[int, float]:
    """Pin the outer boundary vertices nearest to the square's corners at the corners."""
    loop = outer_boundary(mesh)
    return {
        min(loop, key=lambda v: float(np.linalg.norm(mesh.vertices[v, :2] - corner))): t
        for t, corner in zip((0.0, 0.25, 0.5, 0.75), CORNERS, strict=True)
    }


def base_grid() -> QuadMesh:
    """The regular 2 × 2 grid on the square both designs start from."""
    g = grid(2, 2, size=(SIDE, SIDE))
    return g.with_vertices(g.vertices - [SIDE / 2, SIDE / 2, 0.0])


def build(rules) -> QuadMesh:
    mesh, _ = apply_rules(base_grid(), rules, parametric_square(SIDE), square_anchors)
    return mesh


@cache
def pillow_inputs() -> tuple[QuadMesh, QuadMesh]:
    """Designs A (centre pole) and B (corner poles), both with the common ring."""
    return build((RING, CENTRE_POLE)), build((RING, CORNER_POLES))


@cache
def pillow_union():
    """The union of designs A and B by the similarity algebra (the first supermesh found),
    redrawn on the square."""
    from grammar_evo.algebra.union import union

    a, b = pillow_inputs()
    result = union([a, b])
    if not result.supermeshes:
        raise RuntimeError("designs A and B have no union supermesh")
    sm = result.supermeshes[0]
    mesh = embed_on_curve(sm.mesh, parametric_square(SIDE), square_anchors(sm.mesh))
    return result, mesh
