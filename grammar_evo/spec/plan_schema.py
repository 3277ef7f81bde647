"""The plan tables of the ``[problem]`` schema: ``[problem.symmetry]`` (the strip groups'
symmetries), ``[problem.boundary]`` (the plan curve) and ``[problem.surface]`` (the form).
See :mod:`grammar_evo.spec.schema` for the keys."""

from __future__ import annotations

from dataclasses import dataclass

from grammar_evo.checks import check_keys, choice_value, typed_value
from grammar_evo.errors import ConfigError
from grammar_evo.spec.values import number, point, points

BOUNDARY_KINDS = ("ellipse", "circle", "rectangle", "polygon", "mesh")
SURFACE_KINDS = ("fdm", "pillow", "bezier")
PIN_MODES = ("none", "corners", "boundary")


@dataclass(frozen=True)
class SymmetrySpec:
    mirrors: tuple = ()
    rotations: tuple[int, ...] = ()
    center: tuple[float, float] = (0.0, 0.0)
    tolerance: float = 0.05


@dataclass(frozen=True)
class BoundarySpec:
    kind: str = "mesh"
    semi_axes: tuple[float, float] | None = None
    radius: float | None = None
    center: tuple[float, float] = (0.0, 0.0)
    origin: tuple[float, float] | None = None
    size: tuple[float, float] | None = None
    points: tuple[tuple[float, float], ...] = ()
    fit_tolerance: float | None = None
    pin: str = "none"


@dataclass(frozen=True)
class SurfaceSpec:
    """None: the evaluator's default (the gridshell's target rise, the pillow's 2 m)."""

    kind: str = "fdm"
    force_density: float | None = None
    rise: float | None = None
    control_z: tuple[tuple[float, ...], ...] = ()


def parse_symmetry(s: dict) -> SymmetrySpec:
    """Validate ``[problem.symmetry]``.

    Raises
    ------
    ConfigError
        Naming ``[problem.symmetry] key``.
    """
    w = "[problem.symmetry]"
    check_keys(w, s, {"mirrors", "rotations", "center", "tolerance"})
    mirrors = []
    for i, m in enumerate(typed_value(s, w, "mirrors", list, [])):
        if m in ("x", "y"):
            mirrors.append(m)
        else:
            p = point(m, f'{w} mirrors[{i}] ("x", "y" or a direction [dx, dy])')
            if p == (0.0, 0.0):
                raise ConfigError(f"{w} mirrors[{i}] must be a non-zero direction")
            mirrors.append(p)
    rotations = typed_value(s, w, "rotations", list, [])
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 2 for n in rotations):
        raise ConfigError(f"{w} rotations must be orders (integers >= 2), got {rotations!r}")
    center = point(s["center"], f"{w} center") if "center" in s else (0.0, 0.0)
    return SymmetrySpec(
        tuple(mirrors), tuple(rotations), center, number(s, w, "tolerance", 0.05, positive=True)
    )


def parse_boundary(s: dict) -> BoundarySpec:
    """Validate ``[problem.boundary]``.

    Raises
    ------
    ConfigError
        Naming ``[problem.boundary] key``, or a key its ``kind`` does not take or needs.
    """
    w = "[problem.boundary]"
    kind = choice_value(s, w, "kind", BOUNDARY_KINDS, "mesh")
    needs = {
        "ellipse": {"semi_axes"},
        "circle": {"radius"},
        "rectangle": {"size"},
        "polygon": {"points"},
        "mesh": set(),
    }[kind]
    optional = {
        "ellipse": {"center"},
        "circle": {"center"},
        "rectangle": {"origin"},
        "polygon": set(),
        "mesh": set(),
    }[kind]
    check_keys(f"{w} (kind = {kind!r})", s, {"kind", "fit_tolerance", "pin"} | needs | optional)
    for key in sorted(needs - set(s)):
        raise ConfigError(f"{w} {key} is missing (kind = {kind!r} needs it)")
    semi = point(s["semi_axes"], f"{w} semi_axes") if "semi_axes" in s else None
    size = point(s["size"], f"{w} size") if "size" in s else None
    for key, value in (("semi_axes", semi), ("size", size)):
        if value is not None and min(value) <= 0:
            raise ConfigError(f"{w} {key} must be positive, got {list(value)}")
    corners = points(s, w, "points")
    if kind == "polygon" and len(corners) < 3:
        raise ConfigError(f"{w} points must list at least three [x, y] points")
    return BoundarySpec(
        kind=kind,
        semi_axes=semi,
        radius=number(s, w, "radius", None, positive=True),
        center=point(s["center"], f"{w} center") if "center" in s else (0.0, 0.0),
        origin=point(s["origin"], f"{w} origin") if "origin" in s else None,
        size=size,
        points=corners,
        fit_tolerance=number(s, w, "fit_tolerance", None, positive=True),
        pin=choice_value(s, w, "pin", PIN_MODES, "none"),
    )


def parse_surface(s: dict, evaluator: str) -> SurfaceSpec:
    """Validate ``[problem.surface]`` for the built-in ``evaluator``.

    Raises
    ------
    ConfigError
        Naming ``[problem.surface] key``.
    """
    w = "[problem.surface]"
    allowed = ("fdm",) if evaluator == "gridshell" else ("pillow", "bezier")
    kind = choice_value(s, w, "kind", allowed, allowed[0])
    keys = {"fdm": {"force_density", "rise"}, "pillow": {"rise"}, "bezier": {"control_z"}}[kind]
    check_keys(f"{w} (kind = {kind!r})", s, {"kind"} | keys)
    if kind == "fdm" and {"force_density", "rise"} <= set(s):
        raise ConfigError(
            f"{w} give either rise (the force density that reaches it is found) "
            "or force_density, not both"
        )
    control = typed_value(s, w, "control_z", list, [])
    if kind == "bezier":
        if len(control) < 2 or not all(
            isinstance(r, list) and len(r) == len(control[0]) and len(r) >= 2 for r in control
        ):
            raise ConfigError(f"{w} control_z must be a table of at least 2 x 2 heights")
        control = [point(r, f"{w} control_z[{i}]", len(r)) for i, r in enumerate(control)]
    return SurfaceSpec(
        kind,
        number(s, w, "force_density", None, positive=True),
        number(s, w, "rise", None, positive=True),
        tuple(map(tuple, control)),
    )
