"""The ``[problem.structure]`` table of the ``[problem]`` schema: supports, loads, sections,
material (see :mod:`grammar_evo.spec.schema` for the keys), and the check that its points lie
on the plan.

Supports are a base set (``supports``: the whole outer boundary, the curve's corners, every
boundary loop, or ``"points"``: none) and the nodes nearest ``support_points`` added to it,
each within ``support_tolerance``; the gridshell's form finding fixes every boundary vertex,
so there ``support_points`` add columns. Point loads are ``[x, y, kN]`` downwards, all of them
in one load case (the pillow's ``E_P``; with the area load in the gridshell's form finding).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from grammar_evo.checks import check_keys, choice_value, typed_value
from grammar_evo.errors import ConfigError
from grammar_evo.evaluators.supports import SUPPORT_TOLERANCE
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.spec.meshes import inside
from grammar_evo.spec.values import is_finite_number, number, point, points

SUPPORT_KINDS = ("boundary", "corners", "loops", "points")
MATERIALS = {"S235": (210e9, 81e9), "S355": (210e9, 81e9)}
STRUCTURE_KEYS = frozenset(
    {
        "supports",
        "support_points",
        "support_tolerance",
        "area_load",
        "point_loads",
        "sections",
        "material",
        "second_order",
    }
)


@dataclass(frozen=True)
class StructureSpec:
    """A validated ``[problem.structure]``; None and ``()``: the evaluator's default (the
    pillow's 100 kN at the plan's centre when ``point_loads`` is empty)."""

    supports: str | None = None
    support_points: tuple[tuple[float, float], ...] = ()
    support_tolerance: float = SUPPORT_TOLERANCE
    area_load: float | None = None
    point_loads: tuple[tuple[float, float, float], ...] = ()
    interior_section: tuple[float, float] = (114.3, 4.0)
    boundary_section: tuple[float, float] = (457.2, 6.3)
    material: tuple[float, float] = MATERIALS["S235"]
    second_order: bool = True


def parse_structure(s: dict, evaluator: str) -> StructureSpec:
    """Validate ``[problem.structure]`` for ``evaluator``.

    Raises
    ------
    ConfigError
        Naming ``[problem.structure] key`` (and the index of a bad ``point_loads`` or
        ``support_points`` entry), or a key the evaluator does not take.
    """
    w = "[problem.structure]"
    check_keys(w, s, STRUCTURE_KEYS)
    supports = choice_value(s, w, "supports", SUPPORT_KINDS, None) if "supports" in s else None
    columns = points(s, w, "support_points")
    if supports == "points" and not columns:
        raise ConfigError(f"{w} supports = 'points' needs support_points (at least one [x, y])")
    if "support_tolerance" in s and not columns:
        raise ConfigError(f"{w} support_tolerance applies only with support_points")
    if evaluator == "gridshell" and supports not in (None, "boundary", "loops"):
        raise ConfigError(
            f"{w} supports must be 'boundary' for the gridshell evaluator (the form "
            f"finding fixes every boundary vertex; support_points add columns), got {supports!r}"
        )
    loads = _point_loads(s, w)
    if evaluator == "pillow" and "point_loads" in s and not loads:
        raise ConfigError(
            f"{w} point_loads: the pillow's point-load case (E_P) needs at least one "
            "[x, y, kN] (leave the key out for 100 kN at the plan's centre)"
        )
    sections = typed_value(s, w, "sections", dict, {})
    check_keys(f"{w} sections", sections, {"interior", "boundary"})
    frame_keys = {"sections", "material", "second_order"} & set(s)
    if evaluator == "gridshell" and frame_keys:
        raise ConfigError(
            f"{w} {sorted(frame_keys)[0]} applies only to the pillow evaluator "
            "(the gridshell is form-found, not analysed as a frame)"
        )
    return StructureSpec(
        supports=supports,
        support_points=columns,
        support_tolerance=number(s, w, "support_tolerance", SUPPORT_TOLERANCE, positive=True),
        area_load=number(s, w, "area_load", None),
        point_loads=loads,
        interior_section=_section(sections["interior"], f"{w} sections.interior")
        if "interior" in sections
        else StructureSpec.interior_section,
        boundary_section=_section(sections["boundary"], f"{w} sections.boundary")
        if "boundary" in sections
        else StructureSpec.boundary_section,
        material=_material(s, w),
        second_order=typed_value(s, w, "second_order", bool, True),
    )


def _point_loads(s: dict, w: str) -> tuple[tuple[float, float, float], ...]:
    out = []
    for i, entry in enumerate(typed_value(s, w, "point_loads", list, [])):
        where = f"{w} point_loads[{i}]"
        if not isinstance(entry, list) or len(entry) != 3:
            raise ConfigError(
                f"{where} must be a list [x, y, kN] (a plan point and a force), got {entry!r}"
            )
        xy = point(entry[:2], f"{where} (its point [x, y])")
        if not is_finite_number(entry[2]):
            raise ConfigError(
                f"{where}: the force must be a finite number (kN, downwards), got {entry[2]!r}"
            )
        out.append((*xy, float(entry[2])))
    return tuple(out)


def _section(value, where: str) -> tuple[float, float]:
    d, t = point(value, f"{where} (a circular hollow section [D, t] in mm)")
    if not (d > 0 and 0 < t <= d / 2):
        raise ConfigError(f"{where} needs D > 0 and 0 < t <= D/2 (mm), got [{d:g}, {t:g}]")
    return d, t


def _material(s: dict, w: str) -> tuple[float, float]:
    material = s.get("material", "S235")
    if isinstance(material, str):
        if material not in MATERIALS:
            raise ConfigError(
                f"{w} material must be one of {', '.join(MATERIALS)} or "
                f"{{E = ..., G = ...}} in Pa, got {material!r}"
            )
        return MATERIALS[material]
    if not isinstance(material, dict):
        raise ConfigError(f"{w} material must be a name or a table {{E, G}}, got {material!r}")
    check_keys(f"{w} material", material, {"E", "G"})
    moduli = tuple(
        number(material, f"{w} material", k, None, positive=True) or math.nan for k in ("E", "G")
    )
    if any(math.isnan(m) for m in moduli):
        raise ConfigError(f"{w} material needs both E and G (Pa)")
    return moduli


def off_plan(p: Sequence[float], outer: BoundaryCurve, holes: Sequence[BoundaryCurve]) -> float:
    """How far the plan point ``p`` lies off the plan: 0 inside the outer curve and outside
    every hole, else its distance to the curve it lies beyond."""
    xy = np.asarray(p, dtype=float).reshape(1, 2)

    def gap(curve: BoundaryCurve) -> float:
        return float(np.linalg.norm(curve.point(curve.project(xy))[0] - xy[0]))

    if not inside(outer, xy[0]):
        return gap(outer)
    return max([gap(h) for h in holes if inside(h, xy[0])], default=0.0)


def check_on_plan(
    structure: StructureSpec,
    loads: Sequence[Sequence[float]],
    outer: BoundaryCurve,
    holes: Sequence[BoundaryCurve] = (),
) -> None:
    """Check that the point ``loads`` (those ``structure`` states, or an evaluator's
    default) lie on the plan, and each support point within ``support_tolerance`` of it.

    Raises
    ------
    ConfigError
        Naming ``[problem.structure] point_loads[i]`` or ``support_points[i]``.
    """
    w = "[problem.structure]"
    on_edge = 1e-9 * outer.length
    for i, (x, y, _) in enumerate(loads):
        gap = off_plan((x, y), outer, holes)
        if gap > on_edge:
            where = (
                f"point_loads[{i}]"
                if structure.point_loads
                else "point_loads (default: the centre)"
            )
            raise ConfigError(
                f"{w} {where}: the point ({x:g}, {y:g}) is not on the roof: it lies {gap:.3g} "
                "beyond its boundary (outside it or in a hole)"
            )
    for i, (x, y) in enumerate(structure.support_points):
        gap = off_plan((x, y), outer, holes)
        if gap > structure.support_tolerance:
            raise ConfigError(
                f"{w} support_points[{i}]: the point ({x:g}, {y:g}) lies {gap:.3g} off the "
                f"plan, more than support_tolerance = {structure.support_tolerance:g}"
            )
