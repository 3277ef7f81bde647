"""Building a :class:`~grammar_evo.design.problem.DesignProblem` from a validated
:class:`~grammar_evo.spec.schema.ProblemSpec`: read the meshes, unite them, group the strips,
check the plan, configure the evaluator."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict

import numpy as np

from grammar_evo.design.density_options import with_density
from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import DesignSpace
from grammar_evo.errors import ConfigError
from grammar_evo.evaluators import (
    GridshellConfig,
    GridshellEvaluator,
    PillowConfig,
    PillowEvaluator,
)
from grammar_evo.evaluators.plugins import probe
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.geometry.surface import BezierPatch
from grammar_evo.mechanics import Material, circular_hollow_section
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.spec.meshes import (
    boundary_curve,
    bounding_box,
    check_fit,
    check_holes,
    check_quads,
    fit_tolerance,
    hole_curves,
    read_mesh,
    redraw_on_curves,
)
from grammar_evo.spec.schema import ProblemSpec
from grammar_evo.spec.structure import StructureSpec, check_on_plan
from grammar_evo.spec.union_cache import read_cached_union, write_cached_union
from grammar_evo.spec.unions import choose, unite, why_no_union

EVALUATOR_METRICS = {
    "gridshell": GridshellEvaluator.metric_names,
    "pillow": PillowEvaluator.metric_names,
}


def problem_of(problem_config) -> DesignProblem:
    """The problem a config's ``[problem]`` defines: from its spec, or the registered one.

    Raises
    ------
    ConfigError
        Naming the key or file at fault.
    """
    spec = getattr(problem_config, "spec", None)
    if spec is not None:
        return build_problem(spec)
    return get_problem(problem_config.name, **problem_config.params)


def built_from(config, problem: DesignProblem) -> dict:
    """What a run stores of how a problem defined by data was built (inputs, the supermesh
    chosen among how many, provenance, groups) as ``{"problem_info": ...}`` (plain JSON
    data); nothing for a registered problem, whose stored config stays as it was."""
    if getattr(config.problem, "spec", None) is None:
        return {}
    return {"problem_info": json.loads(json.dumps(problem.info))}


def supermesh_of(spec: ProblemSpec) -> tuple[QuadMesh, dict]:
    """The supermesh of ``spec`` and how it was obtained (recorded in the problem's info).
    Its plan reference (whose boundaries ``kind = "mesh"`` and the holes take) is the first
    input, or the supermesh file: see :func:`reference_mesh`.

    Raises
    ------
    ConfigError
        If a file is not a quad mesh, the inputs differ in boundaries, or they have no union
        (with the reasons).
    """
    if spec.supermesh is not None:
        mesh = read_mesh(spec.supermesh.path, "[problem] supermesh")
        return mesh, {"supermesh": spec.supermesh.path, "sha256": spec.supermesh.sha256}
    where = [f"[problem] inputs[{i}] ({f.path})" for i, f in enumerate(spec.inputs)]
    meshes = [read_mesh(f.path, w) for f, w in zip(spec.inputs, where, strict=True)]
    if len(meshes) == 1:
        return meshes[0], {"inputs": [spec.inputs[0].path], "union": "a single input"}
    check_quads(meshes, where)
    cached = read_cached_union(spec)
    if cached is not None:
        return cached
    result = unite(meshes)
    if not result.supermeshes:
        reasons = "; ".join(why_no_union(meshes, result))
        raise ConfigError(f"[problem] inputs have no union supermesh: {reasons}")
    try:
        picked = choose(result, spec.choose, spec.supermesh_index)
    except IndexError as err:
        raise ConfigError(f"[problem] {err}") from err
    sm = result.supermeshes[picked.index]
    info = {
        "inputs": [f.path for f in spec.inputs],
        "supermesh_index": picked.index,
        "supermeshes": picked.n_supermeshes,
        "choice": picked.rule,
        "supermesh_strips": [s.mesh.n_strips for s in result.supermeshes],
        "provenance": list(sm.provenance),
        "supermesh_key": hashlib.sha256(canonical_key(sm.mesh)).hexdigest()[:16],
    }
    write_cached_union(spec, sm.mesh, info)
    return sm.mesh, info


def reference_mesh(spec: ProblemSpec) -> QuadMesh:
    """The mesh whose own plan geometry (outer and inner boundaries) the problem keeps: the
    first input, or the supermesh file."""
    if spec.supermesh is not None:
        return read_mesh(spec.supermesh.path, "[problem] supermesh")
    return read_mesh(spec.inputs[0].path, f"[problem] inputs[0] ({spec.inputs[0].path})")


def plan_of(spec: ProblemSpec) -> tuple[BoundaryCurve, tuple]:
    """The outer plan curve and the hole curves (the reference mesh's inner boundaries)."""
    reference = reference_mesh(spec)
    return boundary_curve(spec.boundary, reference), hole_curves(reference)


def _transforms(spec: ProblemSpec) -> list[np.ndarray]:
    out = [mirror(m if isinstance(m, str) else tuple(m)) for m in spec.symmetry.mirrors]
    for n in spec.symmetry.rotations:
        a = 2 * math.pi / n
        rot = np.eye(3)
        rot[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
        out.append(rot)
    return out


def space_of(spec: ProblemSpec, mesh: QuadMesh) -> DesignSpace:
    """The supermesh with its strip groups (explicit, or orbits under the symmetries).

    Raises
    ------
    ConfigError
        Naming ``[problem] groups`` or ``[problem.symmetry]``.
    """
    if spec.groups is not None:
        try:
            return DesignSpace(mesh, strip_groups(mesh, override=spec.groups))
        except ConfigError as err:
            raise ConfigError(f"[problem] groups: {err}") from err
    center = (*spec.symmetry.center, 0.0)
    try:
        groups = strip_groups(
            mesh, _transforms(spec), center=center, tolerance=spec.symmetry.tolerance
        )
    except ConfigError as err:
        raise ConfigError(
            f"[problem.symmetry]: the symmetry does not map the supermesh onto itself: {err}"
        ) from err
    return DesignSpace(mesh, groups)


def _pillow_config(spec: ProblemSpec, curve: BoundaryCurve, holes=()) -> PillowConfig:
    st: StructureSpec = spec.structure
    origin, size = bounding_box(curve)
    surface = spec.surface
    if surface.kind == "bezier":
        control = surface.control_z
    else:
        h = 16.0 / 15.0 * (2.0 if surface.rise is None else surface.rise)
        net = np.full((4, 4), h)
        net[[0, 0, 3, 3], [0, 3, 0, 3]] = 0.0
        control = tuple(map(tuple, net.tolist()))
    try:
        patch = BezierPatch(control, origin=origin, size=size)
    except ConfigError as err:
        raise ConfigError(f"[problem.surface]: {err}") from err
    centre = (origin[0] + size[0] / 2, origin[1] + size[1] / 2)
    loads = st.point_loads or ((*centre, 100.0),)
    check_on_plan(st, loads, curve, holes)
    return PillowConfig(
        target_faces=spec.target_faces,
        boundary=curve,
        holes=tuple(holes),
        surface=patch,
        material=Material(*st.material),
        inner_section=circular_hollow_section(*(v / 1e3 for v in st.interior_section)),
        boundary_section=circular_hollow_section(*(v / 1e3 for v in st.boundary_section)),
        surface_load=1e3 * (st.area_load if st.area_load is not None else 2.0),
        point_loads=tuple((x, y, 1e3 * force) for x, y, force in loads),
        second_order=st.second_order,
        pin=spec.boundary.pin,
        reject_concave=False if spec.reject_concave is None else spec.reject_concave,
        supports=st.supports or "corners",
        support_points=st.support_points,
        support_tolerance=st.support_tolerance,
    )


def _gridshell_config(spec: ProblemSpec, curve: BoundaryCurve, holes=()) -> GridshellConfig:
    """The gridshell's config; a key the spec leaves out keeps the evaluator's default."""
    st: StructureSpec = spec.structure
    check_on_plan(st, st.point_loads, curve, holes)
    options: dict = {}
    if st.point_loads:
        options["point_loads"] = st.point_loads
    if st.support_points:
        options.update(support_points=st.support_points, support_tolerance=st.support_tolerance)
    if spec.structure.area_load is not None:
        options["load"] = spec.structure.area_load
    if spec.surface.force_density is not None:
        options.update(force_density=spec.surface.force_density, rise=None)
    if spec.surface.rise is not None:
        options["rise"] = spec.surface.rise
    if spec.reject_concave is not None:
        options["reject_concave"] = spec.reject_concave
    try:
        return GridshellConfig(
            target_faces=spec.target_faces,
            boundary=curve,
            holes=tuple(holes),
            pin=spec.boundary.pin,
            **options,
        )
    except ValueError as err:
        raise ConfigError(f"[problem.structure] / [problem.surface]: {err}") from err


def evaluator_of(spec: ProblemSpec, mesh: QuadMesh):
    """The evaluator ``spec`` names, configured for the supermesh ``mesh``.

    Raises
    ------
    ConfigError
        If a boundary of the supermesh does not fit the stated plan, or a plug-in evaluator
        cannot be loaded or fails on the supermesh.
    """
    if spec.evaluator not in EVALUATOR_METRICS:
        return probe(spec.evaluator, spec.evaluator_params, mesh, spec.target_faces)
    curve, holes = plan_of(spec)
    tolerance = fit_tolerance(spec.boundary, curve)
    check_fit(mesh, curve, tolerance, "[problem.boundary]")
    check_holes(mesh, holes, tolerance, "[problem.boundary]")
    if spec.evaluator == "gridshell":
        return GridshellEvaluator(_gridshell_config(spec, curve, holes))
    return PillowEvaluator(_pillow_config(spec, curve, holes))


def build_problem(
    spec: ProblemSpec, mesh: QuadMesh | None = None, info: dict | None = None
) -> DesignProblem:
    """The design problem ``spec`` defines (on ``mesh`` instead of the spec's supermesh when
    given: a problem whose supermesh is rebuilt from its rules), with ``info`` added to what
    its info records of how it was built.

    Raises
    ------
    ConfigError
        Naming the key or file at fault (see :func:`supermesh_of`, :func:`space_of`,
        :func:`evaluator_of`), or an objective the evaluator does not compute.
    """
    if mesh is None:
        mesh, found = supermesh_of(spec)
        info = {**found, **(info or {})}
    info = dict(info or {})
    if spec.redraw:
        mesh = redraw_on_curves(mesh, *plan_of(spec))
    space = space_of(spec, mesh)
    try:
        space = with_density(space, spec.density)
    except ConfigError as err:
        raise ConfigError(f"[problem] density: {err}") from err
    evaluator = evaluator_of(spec, mesh)
    metrics = tuple(evaluator.metric_names)
    objectives = spec.objectives or metrics
    for name in objectives:
        if name not in metrics:
            raise ConfigError(
                f"[problem] objectives: {name!r} is not a metric of the "
                f"{spec.evaluator} evaluator (its metrics: {', '.join(metrics)})"
            )
    info = {
        **info,
        "evaluator": spec.evaluator,
        "boundary": asdict(spec.boundary)["kind"],
        "groups": [list(g) for g in space.groups],
    }
    return DesignProblem(spec.name, space, evaluator, tuple(objectives), info)
