"""The paper's two problems as :class:`~grammar_evo.design.problem.DesignProblem` values.

Each supermesh is rebuilt from its rules (and, for the pillow, the similarity algebra) or read
from the COMPAS JSON saved in ``problems/data`` — the same mesh, checked by a test — so that
starting a run does not redo the union search.
"""

from __future__ import annotations

from pathlib import Path

from grammar_evo.design.density_options import with_density
from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace
from grammar_evo.evaluators import (
    GridshellConfig,
    GridshellEvaluator,
    PillowEvaluator,
    pillow_config,
)
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.quadmesh import QuadMesh
from problems.gridshell_variants import DEFAULT_CONSTRUCTION, construction_supermesh

DATA = Path(__file__).resolve().parent / "data"
SYMMETRY = (mirror("x"), mirror("y"))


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


def _space(mesh: QuadMesh) -> DesignSpace:
    return DesignSpace(mesh, strip_groups(mesh, SYMMETRY, tolerance=0.05))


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
    """
    config = GridshellConfig(
        target_faces=target_faces,
        load=load,
        rise=rise,
        force_density=force_density,
        reject_concave=reject_concave,
    )
    space = with_density(_space(gridshell_mesh(rebuild, construction)), density)
    return DesignProblem(
        "gridshell",
        space,
        GridshellEvaluator(config),
        ("LP", "C", "D", "S"),
        {
            "boundary": "ellipse 15 m x 10 m",
            "symmetry": "mirrors x, y",
            "construction": construction,
            "density": density,
            "load": f"{load:g} kN/m2 of plan",
            "rise": "from force density" if rise is None else f"{rise:g} m",
        },
    )


def build_pillow(
    target_faces: int = 500,
    second_order: bool = True,
    reject_concave: bool = False,
    rebuild: bool = False,
) -> DesignProblem:
    """The pillow over the 10 m square, 2 m high, pinned at the corners: metrics L, E_M,
    E_P."""
    config = pillow_config(
        span=10.0,
        height=2.0,
        centre=(0.0, 0.0),
        target_faces=target_faces,
        second_order=second_order,
        reject_concave=reject_concave,
    )
    return DesignProblem(
        "pillow",
        _space(pillow_mesh(rebuild)),
        PillowEvaluator(config),
        ("L", "E_M", "E_P"),
        {"boundary": "square 10 m, 2 m high", "symmetry": "mirrors x, y"},
    )
