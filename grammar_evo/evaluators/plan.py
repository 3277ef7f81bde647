"""The stages both evaluators share: densify the coarse mesh, relax it on its boundary curves
(the outer one and one per hole; in plan, or on a surface patch; a mesh with holes whose
smoothing folds is untangled, see :mod:`grammar_evo.geometry.relax`), and reject folded
patterns and unfinished relaxations."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from grammar_evo.evaluators.core import InvalidDesign, Stages
from grammar_evo.geometry.boundary import coarse_corners
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.geometry.densify import densify, strip_density
from grammar_evo.geometry.relax import RelaxConfig, RelaxResult, relax
from grammar_evo.geometry.surface import BezierPatch
from grammar_evo.mesh.quadmesh import QuadMesh

PIN_MODES = ("none", "corners", "boundary")
"""Which coarse boundary vertices stay where they are placed on the curve, besides those on
the curve's corners: none; the coarse corners (boundary vertices of a single coarse face);
every coarse boundary vertex (the dense ones between them still slide)."""


def check_pin(pin: str) -> None:
    """Raise ValueError unless ``pin`` is one of :data:`PIN_MODES`."""
    if pin not in PIN_MODES:
        raise ValueError(f"pin must be one of {PIN_MODES}, got {pin!r}")


class PlanSettings(Protocol):
    """The plan settings both evaluators' configs carry (GridshellConfig, PillowConfig)."""

    target_faces: int
    boundary: BoundaryCurve
    relax: RelaxConfig
    pin: str
    reject_concave: bool
    holes: Sequence[BoundaryCurve]


def relaxed_plan(
    mesh: QuadMesh, stages: Stages, settings: PlanSettings, surface: BezierPatch | None = None
) -> RelaxResult:
    """Densify ``mesh`` to ``settings.target_faces`` and relax it on ``settings.boundary`` and
    its inner boundaries on ``settings.holes`` (see :func:`~grammar_evo.geometry.relax.relax`;
    on ``surface`` if given), recording the stages "densify" and "relax".

    Raises
    ------
    InvalidDesign
        If the relaxation did not reach its tolerance within its budget, or the relaxed plan
        has inverted (or, with ``reject_concave``, concave) faces.
    GeometryError
        If a boundary cannot be placed on its curve, or the mesh has another number of inner
        boundaries than ``holes`` (none given: they stay where they are).
    """
    target_faces, boundary, relax_config = settings.target_faces, settings.boundary, settings.relax
    pin, reject_concave, holes = settings.pin, settings.reject_concave, settings.holes
    with stages.stage("densify"):
        dense = densify(mesh, strip_density(mesh, target_faces))
    stages.keep("dense", dense)
    with stages.stage("relax"):
        if pin == "corners":
            pinned = dense.coarse_vertices[list(coarse_corners(mesh))]
        elif pin == "boundary":
            pinned = dense.coarse_vertices[sorted(mesh.boundary_vertices)]
        else:
            pinned = np.zeros(0, dtype=np.int64)
        result = relax(
            dense, boundary, relax_config, pinned=pinned, surface=surface, holes=tuple(holes)
        )
    stages.keep("relaxed", result.mesh)
    stages.info.update(
        density=dense.density,
        relax_iterations=result.iterations,
        relax_converged=result.converged,
        relax_residual=result.residual,
        relax_untangled=result.untangled,
    )
    if not result.converged:
        # no residual in the reason: it must read the same for every design it stops
        raise InvalidDesign(
            f"relaxation did not reach its tolerance in {relax_config.iterations} iterations"
        )
    if result.inverted.size:
        raise InvalidDesign(
            f"relaxation folded {result.inverted.size} faces (first: dense "
            f"face {int(result.inverted[0])} of coarse face "
            f"{int(dense.face_origin[result.inverted[0]])})"
        )
    if reject_concave and result.concave.size:
        raise InvalidDesign(
            f"relaxation left {result.concave.size} concave faces (first: "
            f"dense face {int(result.concave[0])} of coarse face "
            f"{int(dense.face_origin[result.concave[0]])})"
        )
    return result
