"""A design problem defined by data: the ``[problem]`` table of an experiment config.

Every key is validated on load and every error is a :class:`~grammar_evo.errors.ConfigError`
naming ``[problem] key`` (or ``[problem.boundary] kind``...); paths are read from the config
file's directory, checked to exist, and stored absolute with the SHA-256 of their bytes, so
that a stored run records exactly which meshes it searched. Schema::

    [problem]
    name = "courtyard"                  # a label (a registered name alone is a shorthand)
    inputs = ["designs/a.json", "designs/b.obj"]   # COMPAS JSON (legacy or 2) or OBJ
    choose = "most_strips"              # most_strips | fewest_strips | first (several unions)
    supermesh_index = 0                 # or pick one by its index (overrides choose)
    redraw = false                      # redraw the supermesh: outer boundary on the plan
                                        # curve, interior by Tutte's embedding
    # supermesh = "supermesh.json"      # instead of inputs: the supermesh itself
    evaluator = "gridshell"             # gridshell | pillow | "package.module:name"
    evaluator_params = {}               # keyword arguments of a plug-in evaluator
    objectives = ["LP", "C", "D", "S"]  # metric names, in objective order
    target_faces = 500                  # dense faces (each strip's density from it)
    density = "full"                    # full | enumerated: the rule that makes denser
                                        # versions of a design one design
    reject_concave = true               # a relaxed plan with a concave quad is invalid
                                        # (default: true for the gridshell, false for the pillow)
    groups = [[0, 1], [2]]              # explicit strip groups, or [problem.symmetry]

    [problem.symmetry]
    mirrors = ["x", "y"]                # "x", "y" or a direction [dx, dy]
    rotations = [4]                     # orders of rotations about the centre
    center = [0.0, 0.0]
    tolerance = 0.05                    # mean vertex mismatch allowed, model units

    [problem.boundary]
    kind = "ellipse"                    # ellipse | circle | rectangle | polygon | mesh
    semi_axes = [7.5, 5.0]              # ellipse; radius for a circle
    center = [0.0, 0.0]                 # ellipse, circle
    # origin = [0, 0], size = [10, 10]  # rectangle;  points = [[x, y], ...]  # polygon
    fit_tolerance = 0.5                 # how far (m) a supermesh boundary vertex may lie off
                                        # the curve (default 2 % of its length)
    pin = "none"                        # none | corners | boundary: coarse boundary vertices
                                        # held where they are placed on the curve

    [problem.surface]
    kind = "fdm"                        # fdm (gridshell) | pillow | bezier (pillow)
    rise = 2.5                          # fdm: target height (m), or force_density = 1.0;
                                        # pillow: the height at the centre (default 2 m)
    # control_z = [[...], ...]          # bezier: control heights over the boundary's box

    [problem.structure]
    supports = "corners"                # boundary | corners | loops | points
    support_points = [[x, y], ...]      # with supports = "points": nodes nearest to these
    area_load = 2.0                     # kN/m², downwards (default: the evaluator's)
    point_loads = [[5.0, 5.0, 100.0]]   # [x, y, kN] downwards
    sections = {interior = [114.3, 4.0], boundary = [457.2, 6.3]}   # CHS D x t in mm
    material = "S235"                   # or {E = 210e9, G = 81e9} in Pa
    second_order = true
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grammar_evo.checks import check_keys, choice_value, typed_value
from grammar_evo.errors import ConfigError

BUILTIN_EVALUATORS = ("gridshell", "pillow")
CHOICES = ("most_strips", "fewest_strips", "first")
BOUNDARY_KINDS = ("ellipse", "circle", "rectangle", "polygon", "mesh")
SURFACE_KINDS = ("fdm", "pillow", "bezier")
SUPPORT_KINDS = ("boundary", "corners", "loops", "points")
MATERIALS = {"S235": (210e9, 81e9), "S355": (210e9, 81e9)}
SPEC_KEYS = frozenset(
    {
        "inputs",
        "supermesh",
        "choose",
        "supermesh_index",
        "evaluator",
        "evaluator_params",
        "objectives",
        "target_faces",
        "reject_concave",
        "redraw",
        "density",
        "groups",
        "symmetry",
        "boundary",
        "surface",
        "structure",
    }
)
PIN_MODES = ("none", "corners", "boundary")
MESH_SUFFIXES = (".json", ".obj")


@dataclass(frozen=True)
class MeshFile:
    """A mesh file: its absolute path and the SHA-256 of its bytes."""

    path: str
    sha256: str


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


@dataclass(frozen=True)
class StructureSpec:
    supports: str | None = None
    support_points: tuple[tuple[float, float], ...] = ()
    area_load: float | None = None
    point_loads: tuple[tuple[float, float, float], ...] = ()
    interior_section: tuple[float, float] = (114.3, 4.0)
    boundary_section: tuple[float, float] = (457.2, 6.3)
    material: tuple[float, float] = MATERIALS["S235"]
    second_order: bool = True


@dataclass(frozen=True)
class ProblemSpec:
    """A validated ``[problem]`` table (plain data: it is stored with the run).

    Exactly one of ``inputs`` and ``supermesh`` is set.
    """

    name: str
    evaluator: str
    objectives: tuple[str, ...] | None
    inputs: tuple[MeshFile, ...] = ()
    supermesh: MeshFile | None = None
    choose: str = "most_strips"
    supermesh_index: int | None = None
    evaluator_params: dict | None = None
    target_faces: int = 500
    reject_concave: bool | None = None
    redraw: bool = False
    density: str = "full"
    groups: tuple[tuple[int, ...], ...] | None = None
    symmetry: SymmetrySpec = SymmetrySpec()
    boundary: BoundarySpec = BoundarySpec()
    surface: SurfaceSpec | None = None
    structure: StructureSpec = StructureSpec()


def is_spec(section: dict) -> bool:
    """Whether a ``[problem]`` table defines its problem by data (not a registered name)."""
    return bool(SPEC_KEYS & set(section))


def parse_problem_spec(section: dict, base: Path | None = None) -> ProblemSpec:
    """Validate a ``[problem]`` table that defines a problem from data.

    Parameters
    ----------
    section : dict
        The parsed table.
    base : Path, optional
        Directory relative paths are read from (the config file's; default the working one).

    Raises
    ------
    ConfigError
        Naming ``[problem] key`` for an unknown, missing, mistyped or out-of-range key, a
        missing or unreadable file, or keys that contradict each other.

    Examples
    --------
    >>> import tempfile
    >>> from grammar_evo.mesh.io import write_compas_json
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = write_compas_json(ge.grid(2, 2), folder / "a.json")
    >>> spec = parse_problem_spec({"name": "mine", "supermesh": "a.json",
    ...                            "evaluator": "gridshell"}, base=folder)
    >>> spec.supermesh.path == str(folder / "a.json"), spec.boundary.kind
    (True, 'mesh')
    """
    w = "[problem]"
    base = base or Path.cwd()
    check_keys(w, section, SPEC_KEYS | {"name"})
    name = typed_value(section, w, "name", str, None)
    if name is None:
        raise ConfigError(f"{w} name is missing (a label for the problem)")
    has_inputs, has_super = "inputs" in section, "supermesh" in section
    if has_inputs == has_super:
        raise ConfigError(
            f"{w} needs exactly one of inputs (meshes to unite) and supermesh "
            f"(a supermesh file), got {'both' if has_inputs else 'neither'}"
        )
    inputs: tuple[MeshFile, ...] = ()
    supermesh = None
    if has_inputs:
        files = typed_value(section, w, "inputs", list, None)
        if not files:
            raise ConfigError(f"{w} inputs must list at least one mesh file")
        inputs = tuple(_mesh_file(f, f"{w} inputs[{i}]", base) for i, f in enumerate(files))
    else:
        supermesh = _mesh_file(section["supermesh"], f"{w} supermesh", base)
        for key in ("choose", "supermesh_index"):
            if key in section:
                raise ConfigError(f"{w} {key} applies only with inputs, not with supermesh")
    evaluator = typed_value(section, w, "evaluator", str, None)
    if evaluator is None:
        raise ConfigError(
            f"{w} evaluator is missing: one of {', '.join(BUILTIN_EVALUATORS)} "
            "or 'package.module:name'"
        )
    if evaluator not in BUILTIN_EVALUATORS and ":" not in evaluator:
        raise ConfigError(
            f"{w} evaluator must be one of {', '.join(BUILTIN_EVALUATORS)} or "
            f"'package.module:name' (or a name registered under the entry-point "
            f"group 'grammar_evo.evaluators' as ':name'), got {evaluator!r}"
        )
    params = typed_value(section, w, "evaluator_params", dict, None)
    if params is not None and evaluator in BUILTIN_EVALUATORS:
        raise ConfigError(
            f"{w} evaluator_params applies only to a plug-in evaluator; the "
            f"{evaluator} evaluator is set by [problem.boundary], "
            "[problem.surface] and [problem.structure]"
        )
    objectives = typed_value(section, w, "objectives", list, None)
    if objectives is not None:
        if not objectives or not all(isinstance(o, str) and o for o in objectives):
            raise ConfigError(
                f"{w} objectives must be a non-empty list of metric names, got {objectives!r}"
            )
        if len(set(objectives)) != len(objectives):
            raise ConfigError(f"{w} objectives must be distinct, got {objectives}")
        objectives = tuple(objectives)
    index = typed_value(section, w, "supermesh_index", int, None)
    if index is not None and index < 0:
        raise ConfigError(f"{w} supermesh_index must be >= 0, got {index}")
    target = typed_value(section, w, "target_faces", int, 500)
    if target < 1:
        raise ConfigError(f"{w} target_faces must be an integer >= 1, got {target}")
    groups = _groups(section, w)
    if groups is not None and "symmetry" in section:
        raise ConfigError(f"{w} give either groups or [problem.symmetry], not both")
    builtin = evaluator in BUILTIN_EVALUATORS
    if section.get("redraw") and not builtin:
        raise ConfigError(
            f"{w} redraw needs a plan boundary: it applies only to the built-in evaluators"
        )
    for table in ("boundary", "surface", "structure"):
        if table in section and not builtin:
            raise ConfigError(
                f"[problem.{table}] applies only to the built-in evaluators, not "
                f"{evaluator!r} (give its parameters in evaluator_params)"
            )
    return ProblemSpec(
        name=name,
        evaluator=evaluator,
        objectives=objectives,
        inputs=inputs,
        supermesh=supermesh,
        choose=choice_value(section, w, "choose", CHOICES, "most_strips"),
        supermesh_index=index,
        evaluator_params=params,
        target_faces=target,
        reject_concave=typed_value(section, w, "reject_concave", bool, None),
        redraw=typed_value(section, w, "redraw", bool, False),
        groups=groups,
        density=choice_value(section, w, "density", ("full", "enumerated"), "full"),
        symmetry=_symmetry(_table(section, "symmetry")),
        boundary=_boundary(_table(section, "boundary"), base),
        surface=_surface(_table(section, "surface"), evaluator) if builtin else None,
        structure=_structure(_table(section, "structure"), evaluator),
    )


def _mesh_file(value: Any, where: str, base: Path) -> MeshFile:
    if not isinstance(value, str) or not value.strip():
        raise ConfigError(f"{where} must be a mesh file path, got {value!r}")
    path = Path(value)
    path = path if path.is_absolute() else base / path
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise ConfigError(f"{where}: {path} is not a mesh file: expected .json (COMPAS) or .obj")
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError as err:
        raise ConfigError(f"{where}: no such file {path}") from err
    except OSError as err:
        raise ConfigError(f"{where}: cannot read {path}: {err.strerror or err}") from err
    return MeshFile(str(path.resolve()), digest)


def _table(section: dict, name: str) -> dict:
    value = section.get(name, {})
    if not isinstance(value, dict):
        raise ConfigError(f"[problem.{name}] must be a table, got {value!r}")
    return value


def _number(
    section: dict, where: str, key: str, default: float | None, positive: bool = False
) -> float | None:
    value = typed_value(section, where, key, (int, float), default)
    if value is None:
        return None
    if not math.isfinite(value) or (positive and value <= 0):
        kind = "a positive, finite number" if positive else "a finite number"
        raise ConfigError(f"{where} {key} must be {kind}, got {value}")
    return float(value)


def _point(value: Any, where: str, dim: int = 2) -> tuple[float, ...]:
    if (
        not isinstance(value, list)
        or len(value) != dim
        or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            for x in value
        )
    ):
        raise ConfigError(f"{where} must be a list of {dim} finite numbers, got {value!r}")
    return tuple(float(x) for x in value)


def _points(section: dict, where: str, key: str, dim: int = 2) -> tuple[tuple[float, ...], ...]:
    value = typed_value(section, where, key, list, [])
    return tuple(_point(p, f"{where} {key}[{i}]", dim) for i, p in enumerate(value))


def _groups(section: dict, where: str) -> tuple[tuple[int, ...], ...] | None:
    value = typed_value(section, where, "groups", list, None)
    if value is None:
        return None
    if not value or not all(
        isinstance(g, list)
        and g
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in g)
        for g in value
    ):
        raise ConfigError(
            f"{where} groups must be a non-empty list of non-empty lists of strip "
            f"indices, got {value!r}"
        )
    return tuple(tuple(g) for g in value)


def _symmetry(s: dict) -> SymmetrySpec:
    w = "[problem.symmetry]"
    check_keys(w, s, {"mirrors", "rotations", "center", "tolerance"})
    mirrors = []
    for i, m in enumerate(typed_value(s, w, "mirrors", list, [])):
        if m in ("x", "y"):
            mirrors.append(m)
        else:
            p = _point(m, f'{w} mirrors[{i}] ("x", "y" or a direction [dx, dy])')
            if p == (0.0, 0.0):
                raise ConfigError(f"{w} mirrors[{i}] must be a non-zero direction")
            mirrors.append(p)
    rotations = typed_value(s, w, "rotations", list, [])
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 2 for n in rotations):
        raise ConfigError(f"{w} rotations must be orders (integers >= 2), got {rotations!r}")
    center = _point(s["center"], f"{w} center") if "center" in s else (0.0, 0.0)
    return SymmetrySpec(
        tuple(mirrors), tuple(rotations), center, _number(s, w, "tolerance", 0.05, positive=True)
    )


def _boundary(s: dict, base: Path) -> BoundarySpec:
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
    semi = _point(s["semi_axes"], f"{w} semi_axes") if "semi_axes" in s else None
    size = _point(s["size"], f"{w} size") if "size" in s else None
    for key, value in (("semi_axes", semi), ("size", size)):
        if value is not None and min(value) <= 0:
            raise ConfigError(f"{w} {key} must be positive, got {list(value)}")
    points = _points(s, w, "points")
    if kind == "polygon" and len(points) < 3:
        raise ConfigError(f"{w} points must list at least three [x, y] points")
    return BoundarySpec(
        kind=kind,
        semi_axes=semi,
        radius=_number(s, w, "radius", None, positive=True),
        center=_point(s["center"], f"{w} center") if "center" in s else (0.0, 0.0),
        origin=_point(s["origin"], f"{w} origin") if "origin" in s else None,
        size=size,
        points=points,
        fit_tolerance=_number(s, w, "fit_tolerance", None, positive=True),
        pin=choice_value(s, w, "pin", PIN_MODES, "none"),
    )


def _surface(s: dict, evaluator: str) -> SurfaceSpec:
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
        control = [_point(r, f"{w} control_z[{i}]", len(r)) for i, r in enumerate(control)]
    return SurfaceSpec(
        kind,
        _number(s, w, "force_density", None, positive=True),
        _number(s, w, "rise", None, positive=True),
        tuple(map(tuple, control)),
    )


def _section(value: Any, where: str) -> tuple[float, float]:
    d, t = _point(value, f"{where} (a circular hollow section [D, t] in mm)")
    if not (d > 0 and 0 < t <= d / 2):
        raise ConfigError(f"{where} needs D > 0 and 0 < t <= D/2 (mm), got [{d:g}, {t:g}]")
    return d, t


def _structure(s: dict, evaluator: str) -> StructureSpec:
    w = "[problem.structure]"
    check_keys(
        w,
        s,
        {
            "supports",
            "support_points",
            "area_load",
            "point_loads",
            "sections",
            "material",
            "second_order",
        },
    )
    supports = choice_value(s, w, "supports", SUPPORT_KINDS, None) if "supports" in s else None
    points = _points(s, w, "support_points")
    if (supports == "points") != bool(points):
        raise ConfigError(
            f"{w} support_points goes with supports = 'points' (and it needs at least one point)"
        )
    if evaluator == "gridshell" and supports not in (None, "boundary", "loops"):
        raise ConfigError(
            f"{w} supports must be 'boundary' for the gridshell evaluator (the "
            f"form finding fixes every boundary vertex), got {supports!r}"
        )
    loads = _points(s, w, "point_loads", 3)
    if evaluator == "pillow" and len(loads) > 1:
        raise ConfigError(
            f"{w} point_loads: the pillow evaluator takes one point load (its "
            f"E_P load case), got {len(loads)}"
        )
    if evaluator == "gridshell" and loads:
        raise ConfigError(f"{w} point_loads: the gridshell evaluator takes only an area load")
    sections = typed_value(s, w, "sections", dict, {})
    check_keys(f"{w} sections", sections, {"interior", "boundary"})
    frame_keys = {"sections", "material", "second_order"} & set(s)
    if evaluator == "gridshell" and frame_keys:
        raise ConfigError(
            f"{w} {sorted(frame_keys)[0]} applies only to the pillow evaluator "
            "(the gridshell is form-found, not analysed as a frame)"
        )
    material = s.get("material", "S235")
    if isinstance(material, str):
        if material not in MATERIALS:
            raise ConfigError(
                f"{w} material must be one of {', '.join(MATERIALS)} or "
                f"{{E = ..., G = ...}} in Pa, got {material!r}"
            )
        moduli = MATERIALS[material]
    elif isinstance(material, dict):
        check_keys(f"{w} material", material, {"E", "G"})
        moduli = tuple(
            _number(material, f"{w} material", k, None, positive=True) or math.nan
            for k in ("E", "G")
        )
        if any(math.isnan(m) for m in moduli):
            raise ConfigError(f"{w} material needs both E and G (Pa)")
    else:
        raise ConfigError(f"{w} material must be a name or a table {{E, G}}, got {material!r}")
    return StructureSpec(
        supports=supports,
        support_points=points,
        area_load=_number(s, w, "area_load", None),
        point_loads=loads,
        interior_section=_section(sections["interior"], f"{w} sections.interior")
        if "interior" in sections
        else StructureSpec.interior_section,
        boundary_section=_section(sections["boundary"], f"{w} sections.boundary")
        if "boundary" in sections
        else StructureSpec.boundary_section,
        material=moduli,
        second_order=typed_value(s, w, "second_order", bool, True),
    )


def spec_from_dict(data: dict) -> ProblemSpec:
    """The inverse of ``dataclasses.asdict`` on a :class:`ProblemSpec` (as a run stores it).

    Raises
    ------
    ConfigError
        If ``data`` is not a stored spec.
    """

    def tuples(value: Any) -> Any:
        return tuple(tuples(v) for v in value) if isinstance(value, list) else value

    try:
        d = {k: tuples(v) for k, v in data.items()}
        d["inputs"] = tuple(
            MeshFile(*f) if isinstance(f, tuple) else MeshFile(**f) for f in data.get("inputs", ())
        )
        if data.get("supermesh") is not None:
            d["supermesh"] = MeshFile(**data["supermesh"])
        for key, cls in (
            ("symmetry", SymmetrySpec),
            ("boundary", BoundarySpec),
            ("surface", SurfaceSpec),
            ("structure", StructureSpec),
        ):
            if data.get(key) is not None:
                d[key] = cls(**{k: tuples(v) for k, v in data[key].items()})
        if data.get("evaluator_params") is not None:
            d["evaluator_params"] = dict(data["evaluator_params"])
        return ProblemSpec(**d)
    except (TypeError, KeyError, AttributeError) as err:
        raise ConfigError(f"not a stored problem spec: {err}") from err
