"""A scalable family of gridshell problems on the 15 m × 10 m ellipse: g = 8 … 32 genes.

Every member starts from the registered gridshell's supermesh (the construction
``two_rings_half_columns``: ten strips in six groups under the two mirrors) and grows by one
stated sequence of strip additions, each of which adds exactly one gene:

* a *ring*: a closed strip along the whole boundary (one strip, its own mirror image);
* a *column pair*: two strips across the plan from the bottom boundary to the top one at
  x = ±x_k (one group of two, mirrored about the y axis);
* a *row pair*: two strips across the plan from end to end at y = ±y_k (one group of two,
  mirrored about the x axis).

The sequence repeats the cycle ring, columns, rows; cycle k (from 0) puts its columns at
x_k = 7.5 m · v(k) and its rows at y_k = 5 m · v(k), with v the base-2 van der Corput sequence
(1/2, 1/4, 3/4, 1/8, 5/8, …), so that new grid lines fall between the earlier ones. Member g
applies the first g − 6 additions, hence member g is member g' < g with more strips (the
members are nested). The groups stay the orbits under both mirrors (the problem's twofold
symmetry), so genes = groups, and the evaluator, its configuration and its objectives
(LP, C, D, S) are the registered gridshell's. Waypoints are plan points on the mesh as redrawn
after the previous addition (boundary on the ellipse, interior by Tutte's embedding).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace
from grammar_evo.errors import ConfigError
from grammar_evo.evaluators import GridshellConfig, GridshellEvaluator
from grammar_evo.grammar.rules import AddStrip, AddStrips, Rule, apply_rules
from grammar_evo.mesh.embedding import parametric_ellipse
from problems.catalog import gridshell_mesh
from problems.gridshell import OBJECTIVES, SEMI_AXES
from problems.gridshell_variants import DEFAULT_CONSTRUCTION

BASE_GENES = 6
"""Genes of the base supermesh (the registered gridshell's default construction)."""
MEMBER_GENES = (8, 12, 16, 20, 24, 32)
SYMMETRY = ("x", "y")


def on_ellipse(degrees: float) -> tuple[float, float]:
    """The point of the ellipse at a polar-parameter angle (degrees)."""
    a, b = SEMI_AXES
    t = np.radians(degrees)
    return (float(a * np.cos(t)), float(b * np.sin(t)))


RING = AddStrip(
    tuple(on_ellipse(t) for t in (45.0, 135.0, 225.0, 315.0)),
    along_boundary=True,
    closed=True,
    label="ring",
)


def van_der_corput(k: int) -> float:
    """The k-th term (from 0) of the base-2 van der Corput sequence: 1/2, 1/4, 3/4, 1/8, …"""
    value, scale, n = 0.0, 0.5, k + 1
    while n:
        value += scale * (n & 1)
        n >>= 1
        scale /= 2
    return value


def columns(x: float) -> AddStrips:
    """Two strips across the plan at x = ±``x``, from the bottom boundary to the top."""
    a, b = SEMI_AXES
    y = b * np.sqrt(1.0 - (x / a) ** 2)
    return AddStrips(
        tuple(
            AddStrip(((s * x, -y), (s * x, y)), label=f"column at x = {s * x:g}")
            for s in (-1.0, 1.0)
        ),
        label=f"columns at x = ±{x:g}",
    )


def rows(y: float) -> AddStrips:
    """Two strips across the plan at y = ±``y``, from the left end to the right end."""
    a, b = SEMI_AXES
    x = a * np.sqrt(1.0 - (y / b) ** 2)
    return AddStrips(
        tuple(
            AddStrip(((-x, t * y), (x, t * y)), label=f"row at y = {t * y:g}") for t in (-1.0, 1.0)
        ),
        label=f"rows at y = ±{y:g}",
    )


def growth(n: int) -> tuple[Rule, ...]:
    """The first ``n`` additions of the family's sequence (ring, columns, rows per cycle)."""
    a, b = SEMI_AXES
    out: list[Rule] = []
    k = 0
    while len(out) < n:
        v = van_der_corput(k)
        out += [RING, columns(round(a * v, 4)), rows(round(b * v, 4))]
        k += 1
    return tuple(out[:n])


@dataclass(frozen=True)
class GridshellMember:
    """Member g: its additions to the base supermesh."""

    g: int
    rules: tuple[Rule, ...]


MEMBERS = {g: GridshellMember(g, growth(g - BASE_GENES)) for g in MEMBER_GENES}


def _member(g: int) -> GridshellMember:
    if g not in MEMBERS:
        raise ConfigError(
            f"problem 'scale_gridshell': g must be one of {sorted(MEMBERS)}, got {g!r}"
        )
    return MEMBERS[g]


@cache
def scale_gridshell_space(g: int) -> DesignSpace:
    """The design space of member ``g``: its supermesh and the strip groups under both mirrors.

    Raises
    ------
    ConfigError
        If ``g`` is not a member of the family.
    RuntimeError
        If the rules give another number of groups than ``g`` (a rule that lost its symmetry).
    """
    member = _member(g)
    mesh, _ = apply_rules(
        gridshell_mesh(construction=DEFAULT_CONSTRUCTION),
        member.rules,
        parametric_ellipse(*SEMI_AXES),
    )
    groups = strip_groups(mesh, [mirror(a) for a in SYMMETRY], tolerance=0.05)
    if len(groups) != g:
        raise RuntimeError(f"scale_gridshell member {g} has {len(groups)} groups")
    return DesignSpace(mesh, groups)


def build_scale_gridshell(
    g: int = 8,
    target_faces: int = 500,
    load: float = 1.0,
    rise: float | None = 2.5,
    force_density: float = 1.0,
    reject_concave: bool = False,
) -> DesignProblem:
    """The member of the family with ``g`` genes (8, 12, 16, 20, 24 or 32), evaluated as the
    registered gridshell (:func:`problems.catalog.build_gridshell`, same parameters).

    Raises
    ------
    ConfigError
        If ``g`` is not a member of the family.
    """
    member = _member(g)
    config = GridshellConfig(
        target_faces=target_faces,
        load=load,
        rise=rise,
        force_density=force_density,
        reject_concave=reject_concave,
    )
    return DesignProblem(
        f"scale_gridshell{g}",
        scale_gridshell_space(g),
        GridshellEvaluator(config),
        OBJECTIVES,
        {
            "g": g,
            "boundary": "ellipse 15 m x 10 m",
            "symmetry": "mirrors x, y",
            "base": DEFAULT_CONSTRUCTION,
            "additions": len(member.rules),
            "load": f"{load:g} kN/m2 of plan",
            "rise": "from force density" if rise is None else f"{rise:g} m",
        },
    )
