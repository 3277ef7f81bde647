"""The paper's two problems, built from spec tables by the same builder as a config's
``[problem]`` (:func:`grammar_evo.spec.build_problem`): a registered name is a shorthand for
the table its parameters give (:func:`gridshell_table`, :func:`pillow_table`), the one
``runs/gridshell_spec.toml`` and ``runs/pillow_spec.toml`` write out.

Each supermesh is read from the COMPAS JSON saved in ``problems/data``, or rebuilt from its
rules (and, for the pillow, the similarity algebra) — the same mesh, checked by a test — so
that starting a run does not redo the union search.
"""

from __future__ import annotations

from pathlib import Path

from grammar_evo.design.problem import DesignProblem
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.spec import build_problem, parse_problem_spec
from problems.gridshell_variants import DEFAULT_CONSTRUCTION, construction_supermesh

DATA = Path(__file__).resolve().parent / "data"


def saved_mesh(name: str) -> QuadMesh:
    """A mesh saved in ``problems/data``."""
    return read_compas_json(DATA / f"{name}.json")


# constructions whose supermesh is saved (the others are rebuilt from their rules)
SAVED_GRIDSHELLS = {
    DEFAULT_CONSTRUCTION: "gridshell_supermesh",
    "boundary_bands": "gridshell_boundary_bands",
}


def gridshell_mesh(rebuild: bool = False, construction: str = DEFAULT_CONSTRUCTION) -> QuadMesh:
    """The supermesh of a gridshell construction (:mod:`problems.gridshell_variants`), read
    from ``problems/data`` when saved unless ``rebuild``.

    Raises
    ------
    ConfigError
        If the construction is unknown.
    """
    if rebuild or construction not in SAVED_GRIDSHELLS:
        return construction_supermesh(construction)
    return saved_mesh(SAVED_GRIDSHELLS[construction])


def pillow_mesh(rebuild: bool = False) -> QuadMesh:
    if rebuild:
        from problems.pillow import pillow_union

        return pillow_union()[1]
    return saved_mesh("pillow_supermesh")


def _mirrors() -> dict:
    return {"mirrors": ["x", "y"], "center": [0.0, 0.0], "tolerance": 0.05}


def gridshell_table(
    target_faces: int = 500,
    load: float = 1.0,
    rise: float | None = 2.5,
    force_density: float = 1.0,
    construction: str = DEFAULT_CONSTRUCTION,
    density: str = "full",
    reject_concave: bool = False,
) -> dict:
    """The ``[problem]`` table of the gridshell with these parameters (paths relative to
    ``problems/data``); a construction that is not saved names the default's file, whose
    plan (the ellipse, no holes) it shares."""
    default = SAVED_GRIDSHELLS[DEFAULT_CONSTRUCTION]
    surface = {"kind": "fdm"}
    surface.update({"force_density": force_density} if rise is None else {"rise": rise})
    return {
        "name": "gridshell",
        "supermesh": f"{SAVED_GRIDSHELLS.get(construction, default)}.json",
        "evaluator": "gridshell",
        "objectives": ["LP", "C", "D", "S"],
        "target_faces": target_faces,
        "density": density,
        "reject_concave": reject_concave,
        "symmetry": _mirrors(),
        "boundary": {"kind": "ellipse", "semi_axes": [7.5, 5.0], "center": [0.0, 0.0]},
        "surface": surface,
        "structure": {"supports": "boundary", "area_load": load},
    }


def build_gridshell(
    target_faces: int = 500,
    load: float = 1.0,
    rise: float | None = 2.5,
    force_density: float = 1.0,
    rebuild: bool = False,
    construction: str = DEFAULT_CONSTRUCTION,
    density: str = "full",
    reject_concave: bool = False,
) -> DesignProblem:
    """The gridshell on the 15 m × 10 m ellipse: objectives LP, C, D, S (W, the warp left by
    the planarisation, is reported too).

    ``load`` is the vertical load in kN/m² of plan and ``rise`` the height of the form found
    (m); ``force_density`` is used instead of the rise when ``rise`` is None (see README,
    "Structural cases"). ``construction`` names the supermesh (see
    :data:`problems.gridshell_variants.CONSTRUCTIONS`) and ``density`` the density rule,
    ``"full"`` or ``"enumerated"`` (:mod:`grammar_evo.design.density_options`). A concave quad
    in the relaxed plan is kept unless ``reject_concave``, as in the pillow: form finding and
    planarisation are defined for it and its skewness ``S`` grades it (see
    analysis/baseline_results.md, "Rejections"); a folded one is always rejected.

    Raises
    ------
    ConfigError
        If the construction is unknown, or a parameter is out of range (naming its key).
    """
    table = gridshell_table(
        target_faces, load, rise, force_density, construction, density, reject_concave
    )
    info = {"construction": construction}
    mesh = None
    if rebuild or construction not in SAVED_GRIDSHELLS:
        mesh = gridshell_mesh(rebuild, construction)
        info["supermesh"] = "rebuilt from its rules"
    return build_problem(parse_problem_spec(table, DATA), mesh, info)


def pillow_table(
    target_faces: int = 500, second_order: bool = True, reject_concave: bool = False
) -> dict:
    """The ``[problem]`` table of the pillow with these parameters (paths relative to
    ``problems/data``): the saved supermesh, already redrawn on the square."""
    return {
        "name": "pillow",
        "supermesh": "pillow_supermesh.json",
        "evaluator": "pillow",
        "objectives": ["L", "E_M", "E_P"],
        "target_faces": target_faces,
        "density": "full",
        "reject_concave": reject_concave,
        "symmetry": _mirrors(),
        "boundary": {"kind": "rectangle", "size": [10.0, 10.0], "origin": [-5.0, -5.0]},
        "surface": {"kind": "pillow", "rise": 2.0},
        "structure": {
            "supports": "corners",
            "area_load": 2.0,
            "point_loads": [[0.0, 0.0, 100.0]],
            "sections": {"interior": [114.3, 4.0], "boundary": [457.2, 6.3]},
            "material": "S235",
            "second_order": second_order,
        },
    }


def build_pillow(
    target_faces: int = 500,
    second_order: bool = True,
    reject_concave: bool = False,
    rebuild: bool = False,
) -> DesignProblem:
    """The pillow over the 10 m square, 2 m high, pinned at the corners: metrics L, E_M,
    E_P.

    Raises
    ------
    ConfigError
        If a parameter is out of range (naming its key).
    """
    table = pillow_table(target_faces, second_order, reject_concave)
    mesh = pillow_mesh(rebuild) if rebuild else None
    info = {"supermesh": "rebuilt from its rules and the union"} if rebuild else None
    return build_problem(parse_problem_spec(table, DATA), mesh, info)
