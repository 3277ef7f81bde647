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

    [problem.structure]                 # see grammar_evo.spec.structure
    supports = "corners"                # boundary | corners | loops | points (none but the
                                        # support points); the gridshell: boundary, loops
    support_points = [[x, y], ...]      # supports too: the node nearest each point, within
    support_tolerance = 0.5             # this (m; default 0.5), else the design is invalid
    area_load = 2.0                     # kN/m², downwards (default: the evaluator's)
    point_loads = [[5.0, 5.0, 100.0]]   # [x, y, kN] downwards, all in one load case
    sections = {interior = [114.3, 4.0], boundary = [457.2, 6.3]}   # CHS D x t in mm
    material = "S235"                   # or {E = 210e9, G = 81e9} in Pa
    second_order = true
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grammar_evo.checks import check_keys, choice_value, typed_value
from grammar_evo.errors import ConfigError
from grammar_evo.spec.plan_schema import (
    BoundarySpec,
    SurfaceSpec,
    SymmetrySpec,
    parse_boundary,
    parse_surface,
    parse_symmetry,
)
from grammar_evo.spec.structure import StructureSpec, parse_structure
from grammar_evo.spec.values import table

BUILTIN_EVALUATORS = ("gridshell", "pillow")
CHOICES = ("most_strips", "fewest_strips", "first")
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
MESH_SUFFIXES = (".json", ".obj")


@dataclass(frozen=True)
class MeshFile:
    """A mesh file: its absolute path and the SHA-256 of its bytes."""

    path: str
    sha256: str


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
    for sub in ("boundary", "surface", "structure"):
        if sub in section and not builtin:
            raise ConfigError(
                f"[problem.{sub}] applies only to the built-in evaluators, not "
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
        symmetry=parse_symmetry(table(section, "symmetry")),
        boundary=parse_boundary(table(section, "boundary")),
        surface=parse_surface(table(section, "surface"), evaluator) if builtin else None,
        structure=parse_structure(table(section, "structure"), evaluator),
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
