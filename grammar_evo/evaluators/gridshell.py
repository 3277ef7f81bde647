"""The gridshell of section 3.1: a compression form on an elliptic boundary, planarised.

Workflow: densify to about 500 faces, relax in plan with the boundary sliding on the 15 m ×
10 m ellipse, form-find with the Force Density Method (boundary fixed at z = 0, uniform force
density, a uniform vertical load lumped to the vertices by projected tributary area), then
planarise the quads. Metrics, all to minimise:

* ``LP`` — load path ``Σ f_e l_e`` of the form-found mesh (force × length);
* ``C`` — area-weighted panel curvature of the planarised mesh (-);
* ``D`` — mean vertex movement of the planarisation (m);
* ``S`` — area-weighted panel skewness of the planarised mesh (-).

Units: lengths in m; the force density and the load share one force unit (the defaults,
``q = 1`` per m and 0.3 per m², read as kN/m and kN/m², give ``LP`` in kN·m). The FDM is
solved as a hanging net under the load pointing up, which is the compression shell standing on
the ellipse: with ``q = 1`` the load 0.3 raises a regular grid about 2.7 m (for a uniform net
the rise is close to that of ``Δz = -w/q`` on the ellipse, ``w/q / (2/a² + 2/b²) ≈ 8.7 w/q``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from grammar_evo.evaluators.core import Evaluator, Stages
from grammar_evo.evaluators.plan import check_pin, relaxed_plan
from grammar_evo.geometry.areas import tributary_areas
from grammar_evo.geometry.curves import BoundaryCurve, Ellipse
from grammar_evo.geometry.fdm import force_density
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
    relax : RelaxConfig
    pin : str
        Coarse boundary vertices held on the curve: ``"none"``, ``"corners"``, ``"boundary"``
        (see :data:`grammar_evo.evaluators.plan.PIN_MODES`).
    reject_concave : bool
        Whether a relaxed plan with a concave quad is invalid (an inverted one always is).
    force_density : float
        Uniform force density ``q`` of the edges (force per length).
    load : float
        Vertical load per projected area, lumped by projected tributary area (force per m²).
    planarise : PlanariseConfig
        Iteration budget and tolerance of the planarisation, the same for every design.
    """

    target_faces: int = 500
    boundary: BoundaryCurve = field(default_factory=lambda: Ellipse(7.5, 5.0))
    relax: RelaxConfig = field(default_factory=RelaxConfig)
    pin: str = "none"
    reject_concave: bool = True
    force_density: float = 1.0
    load: float = 0.3
    planarise: PlanariseConfig = field(default_factory=PlanariseConfig)

    def __post_init__(self) -> None:
        check_pin(self.pin)
        if not self.force_density > 0:
            raise ValueError(f"force_density must be positive, got {self.force_density}")
        if not np.isfinite(self.load):
            raise ValueError(f"load must be finite, got {self.load}")


class GridshellEvaluator(Evaluator):
    """Load path, panel curvature, planarisation deviation and panel skewness of a design.

    Examples
    --------
    >>> from grammar_evo.evaluators import GridshellConfig
    >>> evaluator = ge.GridshellEvaluator(GridshellConfig(target_faces=16))  # coarse, fast
    >>> evaluation = evaluator.evaluate(ge.pole_disc(4, radius=5.0))
    >>> evaluation.valid, sorted(evaluation.metrics)
    (True, ['C', 'D', 'LP', 'S'])
    """

    metric_names: ClassVar[tuple[str, ...]] = ("LP", "C", "D", "S")
    units: ClassVar[dict[str, str]] = {"LP": "force·m", "C": "-", "D": "m", "S": "-"}

    def __init__(self, config: GridshellConfig | None = None):
        super().__init__(config or GridshellConfig())

    def _do(self, mesh: QuadMesh, stages: Stages) -> dict[str, float]:
        cfg = self.config
        plan = relaxed_plan(mesh, stages, target_faces=cfg.target_faces, boundary=cfg.boundary,
                            relax_config=cfg.relax, pin=cfg.pin,
                            reject_concave=cfg.reject_concave).mesh
        with stages.stage("fdm"):
            loads = np.zeros((plan.n_vertices, 3))
            loads[:, 2] = cfg.load * tributary_areas(plan.vertices, plan.faces, projected=True)
            found = force_density(plan, plan.boundary_mask, cfg.force_density, loads)
        stages.keep("form_found", found.mesh)
        with stages.stage("planarise"):
            flat = planarise(found.mesh, cfg.planarise)
        stages.keep("planarised", flat.mesh)
        stages.info.update(planarise_iterations=flat.iterations, planarity=flat.planarity,
                           planarise_converged=flat.converged,
                           fdm_residual=float(np.abs(found.residuals[~plan.boundary_mask])
                                              .max(initial=0.0)))
        with stages.stage("metrics"):
            panels = panel_metrics(flat.mesh.vertices, flat.mesh.faces)
        return {"LP": found.load_path, "C": panels["C"], "D": flat.deviation, "S": panels["S"]}
