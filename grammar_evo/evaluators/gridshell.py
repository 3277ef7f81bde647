"""The gridshell of section 3.1: a compression form on an elliptic boundary, planarised.

Workflow: densify to about 500 faces, relax in plan with the boundary sliding on the 15 m ×
10 m ellipse, form-find with the Force Density Method (boundary fixed at z = 0, one uniform
force density, a uniform vertical load per plan area lumped to the vertices by their
projected tributary areas), then planarise the quads. Metrics, all to minimise:

* ``LP`` — load path ``Σ f_e l_e`` of the form-found mesh (force × length);
* ``C`` — area-weighted panel curvature of the form-found mesh (-), the curvature the
  planarisation has to remove. The paper measures what its (unconverged) planarisation
  leaves; solved to its 0.1 mm tolerance that is of the order of ``W`` over a panel size
  (1e-12 to 1e-5 on the paper's designs), rounding noise that cannot rank designs, so the
  same formula is applied before planarisation;
* ``D`` — mean vertex movement of the planarisation (m);
* ``S`` — area-weighted panel skewness of the planarised mesh (-);
* ``W`` — the warp left by the planarisation (m): the largest distance of a quad vertex to
  its least-squares plane, at most the planarisation tolerance (0.1 mm) when the panels can
  all be made planar with the boundary held, more where they cannot. Reported, not one of
  the paper's objectives.

The structural case (see README, "Structural cases"): a load ``load`` per m² of plan (kN/m²),
point loads (kN) shared by the nodes of the face each falls on (bilinear shape functions, as
the pillow's), and a target ``rise`` (m). Every boundary vertex is fixed, and the vertices
nearest given support points (columns) too. The loads are lumped on the plan of the
form-found mesh: with vertical loads and one force density the FDM's horizontal equilibrium
does not depend on the loads, so that plan is known before the heights, and the lumping (and
the point loads' shares) is exact for the final geometry. The heights scale as ``w / q``, so
the force density is set to the one that gives the rise: the form then depends on the
pattern only, and the load scales ``LP``. ``rise=None`` takes ``force_density`` as given
instead. The FDM is solved as a hanging net under the load pointing up, which is the
compression shell standing on the ellipse.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from grammar_evo.errors import GeometryError
from grammar_evo.evaluators.core import Evaluator, Stages
from grammar_evo.evaluators.plan import check_pin, relaxed_plan
from grammar_evo.evaluators.supports import (
    SUPPORT_TOLERANCE,
    check_support_points,
    point_supports,
)
from grammar_evo.geometry.areas import tributary_areas
from grammar_evo.geometry.curves import BoundaryCurve, Ellipse
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.fdm import FDMResult, force_density
from grammar_evo.geometry.loads import check_point_loads, nodal_point_loads
from grammar_evo.geometry.metrics import panel_metrics
from grammar_evo.geometry.planarise import PlanariseConfig, planarise
from grammar_evo.geometry.relax import RelaxConfig
from grammar_evo.mesh.quadmesh import QuadMesh


@dataclass(frozen=True)
class GridshellConfig:
    """Every parameter of the gridshell evaluation.

    Attributes
    ----------
    target_faces : int
        Target number of dense faces (each strip gets density ``round(sqrt(target / F))``).
    boundary : BoundaryCurve
        The plan boundary (default the ellipse of semi-axes 7.5 m and 5 m about the origin).
    holes : tuple of BoundaryCurve
        One curve per inner boundary, on which it slides (empty: inner boundaries stay put).
    relax : RelaxConfig
    pin : str
        Coarse boundary vertices held on the curve: ``"none"``, ``"corners"``, ``"boundary"``
        (see :data:`grammar_evo.evaluators.plan.PIN_MODES`).
    reject_concave : bool
        Whether a relaxed plan with a concave quad is invalid (an inverted one always is).
    load : float
        Vertical load per m² of plan (kN/m²: ``LP`` in kN·m), lumped by the projected
        tributary areas of the form-found mesh.
    point_loads : tuple of (x, y, force)
        Vertical point loads at plan points (force in kN, downwards), with the area load.
    support_points : tuple of (x, y)
        Plan points whose nearest vertices are fixed too (every boundary vertex is).
    support_tolerance : float
        How far (m) the vertex nearest a support point may be; farther makes the design
        invalid.
    rise : float or None
        Target height of the form-found mesh above its supports (m): the uniform force
        density is the one that gives it. None: use ``force_density``.
    force_density : float
        Uniform force density ``q`` of the edges (force per length) when ``rise`` is None.
    planarise : PlanariseConfig
        Iteration budget and tolerance of the planarisation, the same for every design.
    """

    target_faces: int = 500
    boundary: BoundaryCurve = field(default_factory=lambda: Ellipse(7.5, 5.0))
    holes: tuple[BoundaryCurve, ...] = ()
    relax: RelaxConfig = field(default_factory=RelaxConfig)
    pin: str = "none"
    reject_concave: bool = True
    load: float = 1.0
    rise: float | None = 2.5
    force_density: float = 1.0
    planarise: PlanariseConfig = field(default_factory=PlanariseConfig)
    point_loads: tuple[tuple[float, float, float], ...] = ()
    support_points: tuple[tuple[float, float], ...] = ()
    support_tolerance: float = SUPPORT_TOLERANCE

    def __post_init__(self) -> None:
        check_pin(self.pin)
        check_point_loads(self.point_loads)
        check_support_points(self.support_points, self.support_tolerance)
        if not self.force_density > 0:
            raise ValueError(f"force_density must be positive, got {self.force_density}")
        if not (np.isfinite(self.load) and self.load > 0):
            raise ValueError(f"load must be positive and finite, got {self.load}")
        if self.rise is not None and not (np.isfinite(self.rise) and self.rise > 0):
            raise ValueError(f"rise must be positive and finite (or None), got {self.rise}")


class GridshellEvaluator(Evaluator):
    """Load path, panel curvature, planarisation deviation and panel skewness of a design.

    Examples
    --------
    >>> from grammar_evo.evaluators import GridshellConfig
    >>> evaluator = ge.GridshellEvaluator(GridshellConfig(target_faces=16))  # coarse, fast
    >>> evaluation = evaluator.evaluate(ge.pole_disc(4, radius=5.0))
    >>> evaluation.valid, sorted(evaluation.metrics)
    (True, ['C', 'D', 'LP', 'S', 'W'])
    """

    metric_names: ClassVar[tuple[str, ...]] = ("LP", "C", "D", "S", "W")
    units: ClassVar[dict[str, str]] = {"LP": "force·m", "C": "-", "D": "m", "S": "-", "W": "m"}

    def __init__(self, config: GridshellConfig | None = None):
        super().__init__(config or GridshellConfig())

    def _do(self, mesh: QuadMesh, stages: Stages) -> dict[str, float]:
        cfg = self.config
        plan = relaxed_plan(mesh, stages, cfg).mesh
        with stages.stage("fdm"):
            fixed = plan.boundary_mask.copy()
            columns = point_supports(plan, cfg.support_points, cfg.support_tolerance)
            fixed[columns] = True
            found, q = form_find(
                plan, cfg.load, cfg.rise, cfg.force_density, cfg.point_loads, fixed, stages.info
            )
        stages.keep("form_found", found.mesh)
        with stages.stage("planarise"):
            flat = planarise(found.mesh, cfg.planarise)
        stages.keep("planarised", flat.mesh)
        stages.info.update(
            force_density=q,
            planarise_iterations=flat.iterations,
            planarity=flat.planarity,
            planarise_converged=flat.converged,
            fdm_residual=float(np.abs(found.residuals[~fixed]).max(initial=0.0)),
            supports=np.flatnonzero(fixed).tolist(),
        )
        with stages.stage("metrics"):
            curved = panel_metrics(found.mesh.vertices, found.mesh.faces)
            panels = panel_metrics(flat.mesh.vertices, flat.mesh.faces)
        return {
            "LP": found.load_path,
            "C": curved["C"],
            "D": flat.deviation,
            "S": panels["S"],
            "W": flat.planarity,
        }


def form_find(
    plan: DenseMesh,
    load: float,
    rise: float | None,
    force_density_: float,
    point_loads: Sequence[Sequence[float]] = (),
    fixed: np.ndarray | None = None,
    info: dict | None = None,
) -> tuple[FDMResult, float]:
    """Return the FDM equilibrium of ``plan`` under ``load`` per m² of plan and the
    ``point_loads`` ``(x, y, force)``, with the ``fixed`` vertices (default the boundary)
    held, and its uniform force density: the one that gives ``rise``, or ``force_density_``.

    The plan of the equilibrium comes first (no load: vertical loads do not move it), then
    the loads lumped on it, and each point load shared by the nodes of the face of that plan
    it falls on; the heights under a uniform ``q`` are those under ``q = 1`` divided by
    ``q``, so the equilibrium for the rise is the one under ``q = 1`` scaled. The point
    loads' nodes and shares go to ``info`` (``load_nodes``, ``load_shares``) when given.

    Raises
    ------
    GeometryError
        From :func:`~grammar_evo.geometry.fdm.force_density`, if a point load falls on no
        face, or if the load raises no vertex (no rise to scale).
    """
    fixed = plan.boundary_mask if fixed is None else fixed
    loads = np.zeros((plan.n_vertices, 3))
    flat = force_density(plan, fixed, 1.0, loads).mesh
    loads[:, 2] = load * tributary_areas(flat.vertices, flat.faces, projected=True)
    if len(point_loads):
        forces, nodes, shares = nodal_point_loads(flat, point_loads)
        loads[:, 2] += forces
        if info is not None:
            info.update(
                load_nodes=[n.tolist() for n in nodes], load_shares=[w.tolist() for w in shares]
            )
    if rise is None:
        return force_density(plan, fixed, force_density_, loads), force_density_
    unit = force_density(plan, fixed, 1.0, loads)
    xyz = unit.mesh.vertices
    height = float(xyz[:, 2].max())
    if not height > 0:
        raise GeometryError("the load raises no vertex: the mesh has no free vertex")
    # q = height / rise divides the heights by q and multiplies the horizontal forces by q:
    # the residuals of the plan scale by q, the vertical ones stay (the same equilibrium)
    q = height / rise
    mesh = unit.mesh.with_vertices(np.column_stack([xyz[:, :2], xyz[:, 2] / q]))
    u, v = mesh.edges.T
    lengths = np.linalg.norm(mesh.vertices[v] - mesh.vertices[u], axis=1)
    forces = q * lengths
    return FDMResult(
        mesh=mesh,
        forces=forces,
        lengths=lengths,
        residuals=unit.residuals * [q, q, 1.0],
        load_path=float(np.sum(forces * lengths)),
    ), q
