"""Alternative gridshell supermeshes: constructions that all satisfy section 3.1's text.

Each construction starts from the one quad on the 15 m × 10 m ellipse (two strips) and applies
eight strip additions as replayable rules (:mod:`grammar_evo.grammar.rules`), in symmetric
pairs or quadruples, giving ten strips in six groups under the two mirrors (the problem's
twofold symmetry). They differ in how the two heuristics of the text are read: strips forming
a grid (against skewness) and strips following the curvature of the dome (against curvature).

============================  ===========================================================
name                          curvature strips / grid strips
============================  ===========================================================
``boundary_bands``            bands along the boundary wrapping the ends and the sides /
                              columns and rows along the boundary, crossing the plan
                              (the former default, :mod:`problems.gridshell`)
``rings_diagonal_poles``      a closed ring along the boundary and one round the centre;
                              four diagonal strips from the boundary ending in poles at the
                              inner ring / two columns crossing the plan
``rings_half_rows``           the same two closed rings / two columns crossing the plan and
                              four half rows from the sides ending in poles on the inner ring
``rings_half_columns``        the same rings / rows crossing the plan and four half columns
                              from the long sides ending in poles on the inner ring
``end_rings``                 a closed ring round each end of the ellipse and two bands
                              along the long sides / columns and rows crossing the plan
``pole_arcs``                 arcs ending in poles: one round each end, one along each long
                              side from pole to pole / columns and rows crossing the plan
``side_rings``                a band along the boundary round each end and a closed ring
                              round each long side's flank / columns at the ends, rows
                              along the long sides
``side_pole_arcs``            end bands and, on each flank, an arc from pole to pole along
                              the long side / columns, rows along the long sides
``band_pole_arcs``            end bands, side bands from end to end and flank arcs ending in
                              poles / columns
``end_rings_rows``            end bands and a closed ring round each end / columns, rows
                              crossing the plan
``rows_side_rings``           end bands and flank rings / columns, rows dipping into the
                              end bands (the largest space found)
``two_rings_half_columns``    two closed rings that cross: one along the boundary at the
                              ends and inside along the sides, the other the reverse /
                              columns, four half columns from the long sides ending in
                              poles on a ring (the closest to the paper's counts:
                              the registered ``gridshell``'s default)
``two_rings_long_half_columns``  the same with the half columns one edge longer
============================  ===========================================================

The last eight were found by the move search of
:mod:`analysis.studies.gridshell_move_search` and written out here as rules. The problem on
any of them is ``gridshell`` with ``construction = <name>``
(:func:`problems.catalog.build_gridshell`).

Waypoints are plan points on the mesh as redrawn after the previous rule (boundary on the
ellipse, interior by Tutte's embedding), as in :mod:`problems.gridshell`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.space import DesignSpace
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.rules import AddStrip, AddStrips, Rule, apply_rules
from grammar_evo.mesh.embedding import parametric_ellipse
from grammar_evo.mesh.quadmesh import QuadMesh
from problems.gridshell import RULES, SEMI_AXES, initial_quad

SIGNS = (-1.0, 1.0)


@dataclass(frozen=True)
class Construction:
    """A gridshell supermesh as rules on the initial quad."""

    name: str
    summary: str
    rules: tuple[Rule, ...]


def _boundary(*points, label: str = "") -> AddStrip:
    return AddStrip(tuple(points), along_boundary=True, label=label)


def _pair(make: Callable[[float], AddStrip], label: str) -> AddStrips:
    """Two additions mirrored about the y axis (x → −x), read on the same mesh."""
    return AddStrips(tuple(make(s) for s in SIGNS), label=label)


def _pair_y(make: Callable[[float], AddStrip], label: str) -> AddStrips:
    """Two additions mirrored about the x axis (y → −y)."""
    return AddStrips(tuple(make(t) for t in SIGNS), label=label)


def _quadruple(make: Callable[[float, float], AddStrip], label: str) -> AddStrips:
    """Four additions, one per quadrant."""
    return AddStrips(tuple(make(s, t) for s in SIGNS for t in SIGNS), label=label)


# columns along the left and right boundary edges of the initial quad
COLUMNS = _pair(lambda s: _boundary((s * 5.3, -3.5), (s * 5.3, 3.5)), "columns")
# a closed strip along the whole boundary of the initial quad
OUTER_RING = AddStrip(
    ((-5.3, -3.5), (5.3, -3.5), (5.3, 3.5), (-5.3, 3.5)),
    along_boundary=True,
    closed=True,
    label="outer ring",
)


def rings_diagonal_poles() -> Construction:
    """Columns; a ring along the boundary; a ring round the central quad; four diagonal
    strips from the boundary at ±35° ending in poles at the inner ring's corners."""
    inner = AddStrip(
        ((-1.81, -1.36), (1.81, -1.36), (1.81, 1.36), (-1.81, 1.36)),
        closed=True,
        label="inner ring",
    )
    diagonals = _quadruple(
        lambda s, t: AddStrip(
            ((s * 2.87, t * 4.62), (s * 1.52, t * 1.15)), label="diagonal to a pole"
        ),
        "diagonals",
    )
    return Construction(
        "rings_diagonal_poles",
        "closed outer and inner rings, columns, four diagonal pole strips",
        (COLUMNS, OUTER_RING, inner, diagonals),
    )


def rings_half_rows() -> Construction:
    """A ring along the boundary; two columns crossing it from the bottom to the top; a ring
    round the central quad; four half rows from the sides ending in poles on the inner
    ring."""
    columns = _pair(
        lambda s: AddStrip(
            ((s * 5.3, -3.54), (s * 1.77, -1.18), (s * 1.77, 1.18), (s * 5.3, 3.54)), label="column"
        ),
        "columns",
    )
    inner = AddStrip(
        ((-1.81, -1.36), (1.81, -1.36), (1.81, 1.36), (-1.81, 1.36)),
        closed=True,
        label="inner ring",
    )
    half_rows = _quadruple(
        lambda s, t: AddStrip(
            ((s * 6.93, t * 1.91), (s * 4.22, t * 0.77), (s * 1.52, t * 1.15)),
            label="half row to a pole",
        ),
        "half rows",
    )
    return Construction(
        "rings_half_rows",
        "closed outer and inner rings, columns, half rows ending at the ring",
        (OUTER_RING, columns, inner, half_rows),
    )


def rings_half_columns() -> Construction:
    """:func:`rings_half_rows` turned a quarter: rows crossing the plan from end to end, and
    four half columns from the long sides ending in poles on the inner ring (on a square the
    same supermesh; on the ellipse the strips run the other way)."""
    rows = _pair_y(
        lambda t: AddStrip(
            ((-5.3, t * 3.54), (-2.04, t * 1.21), (2.04, t * 1.21), (5.3, t * 3.54)), label="row"
        ),
        "rows",
    )
    inner = AddStrip(
        ((-2.04, -1.21), (2.04, -1.21), (2.04, 1.21), (-2.04, 1.21)),
        closed=True,
        label="inner ring",
    )
    half_columns = _quadruple(
        lambda s, t: AddStrip(
            ((s * 2.87, t * 4.62), (s * 1.15, t * 2.82), (s * 1.73, t * 1.01)),
            label="half column to a pole",
        ),
        "half columns",
    )
    return Construction(
        "rings_half_columns",
        "closed outer and inner rings, rows, half columns ending at the ring",
        (OUTER_RING, rows, inner, half_columns),
    )


def end_rings() -> Construction:
    """Columns; a closed ring round each end (round the end quad of the 1 × 3 row); rows
    along the bottom and top boundary; bands along the boundary of the long sides."""
    rings = _pair(
        lambda s: AddStrip(
            ((s * 2.87, -4.62), (s * 6.93, -1.91), (s * 6.93, 1.91), (s * 2.87, 4.62)),
            closed=True,
            label="end ring",
        ),
        "end rings",
    )
    rows = _pair_y(
        lambda t: _boundary(
            (-6.93, t * 1.91), (-2.87, t * 4.62), (2.87, t * 4.62), (6.93, t * 1.91), label="row"
        ),
        "rows",
    )
    bands = _pair_y(
        lambda t: _boundary(
            (-7.24, t * 1.29),
            (-5.3, t * 3.54),
            (5.3, t * 3.54),
            (7.24, t * 1.29),
            label="side band",
        ),
        "side bands",
    )
    return Construction(
        "end_rings",
        "closed rings round each end, side bands, columns, rows",
        (COLUMNS, rings, rows, bands),
    )


def pole_arcs() -> Construction:
    """Columns and rows along the boundary (a 3 × 3 grid); an arc round each end from a pole
    at an interior corner of the central quad, along the end's boundary edge, to a pole at
    the other; an arc along each long side from pole to pole, passing near the boundary."""
    columns, rows = RULES[0], RULES[1]
    ends = _pair(
        lambda s: AddStrip(
            ((s * 2.3, 1.53), (s * 7.24, 1.29), (s * 7.24, -1.29), (s * 2.3, -1.53)),
            label="end arc",
        ),
        "end arcs",
    )
    sides = _pair_y(
        lambda t: AddStrip(
            (
                (-5.05, t * 0.66),
                (-5.3, t * 3.54),
                (-1.94, t * 4.83),
                (1.94, t * 4.83),
                (5.3, t * 3.54),
                (5.05, t * 0.66),
            ),
            label="side arc",
        ),
        "side arcs",
    )
    return Construction(
        "pole_arcs",
        "arcs ending in poles round the ends and along the sides, columns, rows",
        (columns, rows, ends, sides),
    )


# a band along the boundary round each end, over the three boundary edges of the column
END_BANDS = _pair(
    lambda s: _boundary(
        (s * 2.87, 4.62), (s * 6.93, 1.91), (s * 6.93, -1.91), (s * 2.87, -4.62), label="end band"
    ),
    "end bands",
)
# rows along the boundary of the long sides, from corner to corner of the initial quad
SIDE_ROWS = _pair_y(
    lambda t: _boundary(
        (-5.3, t * 3.54), (-1.94, t * 4.83), (1.94, t * 4.83), (5.3, t * 3.54), label="side row"
    ),
    "side rows",
)


def side_rings() -> Construction:
    """Columns along the ends of the initial quad; a band along the boundary round each end
    (over the column's three boundary edges); rows along the boundary of the long sides,
    from corner to corner; a closed ring round each long side's flank (along the boundary
    there, back through the interior at about a third of the half-width)."""
    rings = _pair_y(
        lambda t: AddStrip(
            (
                (-4.17, t * 4.16),
                (-1.46, t * 4.9),
                (1.46, t * 4.9),
                (4.17, t * 4.16),
                (6.24, t * 2.78),
                (2.53, t * 1.67),
                (-2.53, t * 1.67),
                (-6.24, t * 2.78),
            ),
            closed=True,
            label="flank ring",
        ),
        "flank rings",
    )
    return Construction(
        "side_rings",
        "columns, end bands, rows along the sides, closed rings round the flanks",
        (COLUMNS, END_BANDS, SIDE_ROWS, rings),
    )


def side_pole_arcs() -> Construction:
    """:func:`side_rings` with the flank rings opened: each flank strip runs from a pole
    inside, out to the boundary near the end, along the long side and back in to a pole."""
    arcs = _pair_y(
        lambda t: AddStrip(
            (
                (-2.53, t * 1.67),
                (-6.24, t * 2.78),
                (-4.17, t * 4.16),
                (-1.46, t * 4.9),
                (1.46, t * 4.9),
                (4.17, t * 4.16),
                (6.24, t * 2.78),
                (2.53, t * 1.67),
            ),
            label="flank arc",
        ),
        "flank arcs",
    )
    return Construction(
        "side_pole_arcs",
        "columns, end bands, rows along the sides, flank arcs ending in poles",
        (COLUMNS, END_BANDS, SIDE_ROWS, arcs),
    )


def band_pole_arcs() -> Construction:
    """Columns; end bands; bands along the boundary from the middle of one end round the
    corners and the long side to the middle of the other end (the shipped side bands);
    flank arcs from pole to pole along the long sides, inside those bands."""
    bands = _pair_y(
        lambda t: _boundary(
            (-7.24, t * 1.29),
            (-5.3, t * 3.54),
            (-1.94, t * 4.83),
            (1.94, t * 4.83),
            (5.3, t * 3.54),
            (7.24, t * 1.29),
            label="side band",
        ),
        "side bands",
    )
    arcs = _pair_y(
        lambda t: AddStrip(
            (
                (-2.16, t * 1.55),
                (-4.56, t * 2.23),
                (-4.17, t * 4.16),
                (-1.46, t * 4.9),
                (1.46, t * 4.9),
                (4.17, t * 4.16),
                (4.56, t * 2.23),
                (2.16, t * 1.55),
            ),
            label="flank arc",
        ),
        "flank arcs",
    )
    return Construction(
        "band_pole_arcs",
        "columns, end bands, side bands, flank arcs ending in poles",
        (COLUMNS, END_BANDS, bands, arcs),
    )


def end_rings_rows() -> Construction:
    """Columns; end bands; a closed ring round each end (through the end's boundary and
    back inside the band); rows crossing the plan from corner to corner through the
    interior, weaving past the rings."""
    rings = _pair(
        lambda s: AddStrip(
            (
                (s * 5.3, 3.54),
                (s * 7.24, 1.29),
                (s * 7.24, -1.29),
                (s * 5.3, -3.54),
                (s * 1.94, -4.83),
                (s * 4.59, -1.53),
                (s * 4.59, 1.53),
                (s * 1.94, 4.83),
            ),
            closed=True,
            label="end ring",
        ),
        "end rings",
    )
    rows = _pair_y(
        lambda t: AddStrip(
            (
                (-5.3, t * 3.54),
                (-4.7, t * 2.41),
                (-3.52, t * 2.76),
                (-1.94, t * 4.83),
                (1.94, t * 4.83),
                (3.52, t * 2.76),
                (4.7, t * 2.41),
                (5.3, t * 3.54),
            ),
            label="row",
        ),
        "rows",
    )
    return Construction(
        "end_rings_rows",
        "columns, end bands, closed rings round the ends, rows crossing the plan",
        (COLUMNS, END_BANDS, rings, rows),
    )


def rows_side_rings() -> Construction:
    """Columns; end bands; rows from corner to corner of the initial quad that dip inside
    the end bands and run along the long sides; a closed ring round each flank, inside the
    rows. The largest design space the study found (30 designs)."""
    rows = _pair_y(
        lambda t: AddStrip(
            (
                (-5.3, t * 3.54),
                (-7.24, t * 1.29),
                (-4.59, t * 1.53),
                (-1.94, t * 4.83),
                (1.94, t * 4.83),
                (4.59, t * 1.53),
                (7.24, t * 1.29),
                (5.3, t * 3.54),
            ),
            label="row",
        ),
        "rows",
    )
    rings = _pair_y(
        lambda t: AddStrip(
            (
                (-5.01, t * 2.67),
                (-4.17, t * 4.16),
                (-1.46, t * 4.9),
                (1.46, t * 4.9),
                (4.17, t * 4.16),
                (5.01, t * 2.67),
                (3.52, t * 2.88),
                (4.09, t * 1.07),
                (1.39, t * 1.49),
                (-1.39, t * 1.49),
                (-4.09, t * 1.07),
                (-3.52, t * 2.88),
            ),
            closed=True,
            label="flank ring",
        ),
        "flank rings",
    )
    return Construction(
        "rows_side_rings",
        "columns, end bands, rows along the sides, closed rings round the flanks inside them",
        (COLUMNS, END_BANDS, rows, rings),
    )


_TWO_RINGS_OUTER = AddStrip(
    (
        (-2.87, -4.62),
        (2.87, -4.62),
        (6.93, -1.91),
        (6.93, 1.91),
        (2.87, 4.62),
        (-2.87, 4.62),
        (-6.93, 1.91),
        (-6.93, -1.91),
    ),
    along_boundary=True,
    closed=True,
    label="outer ring",
)
_TWO_RINGS_INNER = AddStrip(
    (
        (-4.37, 0.82),
        (-4.37, -0.82),
        (-6.93, -1.91),
        (-2.87, -4.62),
        (2.87, -4.62),
        (6.93, -1.91),
        (4.37, -0.82),
        (4.37, 0.82),
        (6.93, 1.91),
        (2.87, 4.62),
        (-2.87, 4.62),
        (-6.93, 1.91),
    ),
    closed=True,
    label="second ring",
)


def two_rings_half_columns() -> Construction:
    """Columns along the ends; a closed ring along the whole boundary; a second closed ring
    through the old boundary vertices on the long sides and inside the first ring at the
    ends, so that the two rings cross (redrawn, one runs near the boundary at the ends and
    inside along the long sides, the other the reverse); four half columns from the long
    sides ending in poles on a ring. 26 designs, as the paper, none rejected by the
    evaluator; the closest to the paper's counts of all constructions met."""
    half_columns = _quadruple(
        lambda s, t: AddStrip(
            ((s * 2.87, t * 4.62), (s * 1.64, t * 2.32), (s * 4.03, t * 1.61)),
            label="half column to a pole on a ring",
        ),
        "half columns",
    )
    return Construction(
        "two_rings_half_columns",
        "columns, a ring along the boundary, a "
        "second ring crossing it, half columns ending in poles on a ring",
        (COLUMNS, _TWO_RINGS_OUTER, _TWO_RINGS_INNER, half_columns),
    )


def two_rings_long_half_columns() -> Construction:
    """:func:`two_rings_half_columns` with each half column one edge longer, ending in a pole
    inside the ring. Also 26 designs."""
    half_columns = _quadruple(
        lambda s, t: AddStrip(
            (
                (s * 2.87, t * 4.62),
                (s * 1.64, t * 2.32),
                (s * 4.03, t * 1.61),
                (s * 3.51, t * 0.59),
            ),
            label="half column to a pole inside the ring",
        ),
        "half columns",
    )
    return Construction(
        "two_rings_long_half_columns",
        "columns, a ring along the boundary, a "
        "second ring crossing it, longer half columns ending in poles",
        (COLUMNS, _TWO_RINGS_OUTER, _TWO_RINGS_INNER, half_columns),
    )


def boundary_bands() -> Construction:
    """The former default supermesh (:mod:`problems.gridshell`)."""
    return Construction("boundary_bands", "bands along the boundary, columns, rows", RULES)


DEFAULT_CONSTRUCTION = "two_rings_half_columns"
CONSTRUCTIONS: dict[str, Callable[[], Construction]] = {
    "boundary_bands": boundary_bands,
    "rings_diagonal_poles": rings_diagonal_poles,
    "rings_half_rows": rings_half_rows,
    "rings_half_columns": rings_half_columns,
    "end_rings": end_rings,
    "pole_arcs": pole_arcs,
    "side_rings": side_rings,
    "side_pole_arcs": side_pole_arcs,
    "band_pole_arcs": band_pole_arcs,
    "end_rings_rows": end_rings_rows,
    "rows_side_rings": rows_side_rings,
    "two_rings_half_columns": two_rings_half_columns,
    "two_rings_long_half_columns": two_rings_long_half_columns,
}


@cache
def construction_supermesh(name: str) -> QuadMesh:
    """The supermesh of a named construction, redrawn on the ellipse.

    Raises
    ------
    ConfigError
        If the name is not one of :data:`CONSTRUCTIONS`.
    """
    if name not in CONSTRUCTIONS:
        raise ConfigError(
            f"gridshell construction must be one of {sorted(CONSTRUCTIONS)}, got {name!r}"
        )
    mesh, _ = apply_rules(
        initial_quad(), CONSTRUCTIONS[name]().rules, parametric_ellipse(*SEMI_AXES)
    )
    return mesh


def construction_space(name: str) -> DesignSpace:
    """The supermesh of a construction with its strips grouped under the two mirrors."""
    mesh = construction_supermesh(name)
    return DesignSpace(mesh, strip_groups(mesh, [mirror("x"), mirror("y")], tolerance=0.05))
