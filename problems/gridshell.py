"""The gridshell on an ellipse (the paper's section 3.1): enumeration from a single design.

The elliptic boundary is 15 m × 10 m (semi-axes 7.5 m and 5 m). The supermesh starts from one
quad with its corners on the ellipse at ±45° (two strips) and grows by eight strip additions,
in four symmetric pairs, each pair read on the same mesh and added in sequence:

1. two columns along the left and right boundary edges (grid strips: against skewness);
2. two rows along the bottom and top boundary (grid strips);
3. two bands wrapping the left and right ends of the ellipse, each along the boundary from the
   bottom side round both corners of its end to the top side (strips following the curved
   boundary: against curvature);
4. two bands wrapping the bottom and top, round the ends of the first bands (curvature).

Ten strips result, in six groups under the twofold symmetry (mirrors about both axes): the
two initial strips alone and the four pairs. After each rule the mesh is redrawn with its
boundary on the ellipse and interior vertices by Tutte's embedding, so waypoints stay valid.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.space import DesignSpace
from grammar_evo.grammar.rules import AddStrip, AddStrips, apply_rules
from grammar_evo.mesh.embedding import parametric_ellipse
from grammar_evo.mesh.quadmesh import QuadMesh

SEMI_AXES = (7.5, 5.0)
OBJECTIVES = ("LP", "C", "D", "S")


def _boundary(*points: tuple[float, float], label: str) -> AddStrip:
    return AddStrip(tuple(points), along_boundary=True, label=label)


RULES = (
    AddStrips(
        (
            _boundary((-5.3, -3.5), (-5.3, 3.5), label="left column"),
            _boundary((5.3, -3.5), (5.3, 3.5), label="right column"),
        ),
        label="columns",
    ),
    AddStrips(
        (
            _boundary((-6.9, -1.9), (-2.9, -4.6), (2.9, -4.6), (6.9, -1.9), label="bottom row"),
            _boundary((-6.9, 1.9), (-2.9, 4.6), (2.9, 4.6), (6.9, 1.9), label="top row"),
        ),
        label="rows",
    ),
    AddStrips(
        (
            _boundary((-1.9, -4.8), (-5.3, -3.5), (-5.3, 3.5), (-1.9, 4.8), label="left band"),
            _boundary((1.9, -4.8), (5.3, -3.5), (5.3, 3.5), (1.9, 4.8), label="right band"),
        ),
        label="end bands",
    ),
    AddStrips(
        (
            _boundary((-6.2, -2.8), (-4.2, -4.2), (4.2, -4.2), (6.2, -2.8), label="bottom band"),
            _boundary((-6.2, 2.8), (-4.2, 4.2), (4.2, 4.2), (6.2, 2.8), label="top band"),
        ),
        label="side bands",
    ),
)


def initial_quad(semi_axes: tuple[float, float] = SEMI_AXES) -> QuadMesh:
    """One quad with its corners on the ellipse at ±45° and ±135°."""
    a, b = semi_axes
    c = np.cos(np.pi / 4)
    return QuadMesh(
        [(-a * c, -b * c), (a * c, -b * c), (a * c, b * c), (-a * c, b * c)], [(0, 1, 2, 3)]
    )


@cache
def gridshell_supermesh() -> tuple[QuadMesh, tuple[tuple[int, ...], ...]]:
    """The ten-strip supermesh and the polyedge of each addition (vertex paths)."""
    mesh, record = apply_rules(initial_quad(), RULES, parametric_ellipse(*SEMI_AXES))
    return mesh, tuple(record)


def gridshell_space() -> DesignSpace:
    """The supermesh with its strips grouped under the two mirror symmetries."""
    mesh, _ = gridshell_supermesh()
    return DesignSpace(mesh, strip_groups(mesh, [mirror("x"), mirror("y")], tolerance=0.05))
