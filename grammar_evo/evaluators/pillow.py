"""The pillow-shaped gridshell of section 3.2: a steel frame on a Bézier surface.

Workflow: densify to about 500 faces, map onto the pillow surface
(:func:`~grammar_evo.geometry.surface.pillow_patch`, 2 m high) and relax on it, weighted by
the 3D face areas, with the boundary sliding on the 10 m square (a coarse boundary vertex
pinned on each corner), and analyse the frame whose
nodes are the dense vertices and whose bars are the dense edges: CHS 114.3 × 4 inside, CHS
457.2 × 6.3 on the boundary, steel S235, the four corner nodes pinned (translations fixed),
second order. Load cases, solved together on one factorisation:

* mesh load — 2 kN/m² of surface downwards, lumped to the nodes by their 3D tributary areas
  on the final (relaxed) surface;
* point load — 100 kN downwards at the centre of the square, shared among the nodes of the
  face it falls on by the face's shape functions (bilinear on a quad, inverse-mapped in plan:
  the load is vertical and the surface a height field), all of it on a node that lies there
  (:func:`~grammar_evo.geometry.loads.point_load_shares`). Several point loads may be given:
  they act together, as one load case.

Metrics, all to minimise: ``L`` — edge-length disparity ``(l_max - l_min) / l_tot`` of the
lifted mesh (-); ``E_M`` and ``E_P`` — strain energies ``½ fᵀu`` under the mesh and the point
loads (J). Units are SI: m, N, Pa, J.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from grammar_evo.evaluators.core import Evaluator, InvalidDesign, Stages
from grammar_evo.evaluators.plan import check_pin, relaxed_plan
from grammar_evo.evaluators.supports import SUPPORT_TOLERANCE, check_supports, support_nodes
from grammar_evo.geometry.areas import tributary_areas
from grammar_evo.geometry.curves import BoundaryCurve, square
from grammar_evo.geometry.loads import check_point_loads, nodal_point_loads
from grammar_evo.geometry.metrics import edge_length_disparity
from grammar_evo.geometry.relax import RelaxConfig
from grammar_evo.geometry.surface import BezierPatch, pillow_patch
from grammar_evo.mechanics import (
    CHS_114_3X4,
    CHS_457_2X6_3,
    STEEL_S235,
    FrameModel,
    Material,
    Section,
    analyse,
    support_mask,
)
from grammar_evo.mesh.quadmesh import QuadMesh


@dataclass(frozen=True)
class PillowConfig:
    """Every parameter of the pillow evaluation (SI units).

    Attributes
    ----------
    target_faces : int
    boundary : BoundaryCurve
        Plan boundary; its corners are the supports (default the square [0, 10]²).
    surface : BezierPatch
        The surface the mesh is relaxed on (default the 2 m pillow over the square).
    holes : tuple of BoundaryCurve
        One curve per inner boundary, on which it slides (empty: inner boundaries stay put).
    relax : RelaxConfig
        Its ``corner_vertices`` names the coarse vertices on the corners (default: nearest).
    pin : str
        Other coarse boundary vertices held on the curve (see
        :data:`grammar_evo.evaluators.plan.PIN_MODES`).
    reject_concave : bool
    material : Material
    inner_section, boundary_section : Section
    surface_load : float
        Mesh load in N/m² of surface, downwards.
    point_loads : tuple of (x, y, force)
        The point loads of the point-load case, acting together: plan point (m) and force
        (N, downwards), at least one.
    shear : bool
        Whether the bars deform in shear too (Timoshenko beams with the tubes' shear areas);
        off by default, as in the paper (see README, "Structural cases").
    second_order : bool
    analysis_tol : float
        Relative convergence tolerance of the second-order iteration (see
        :func:`grammar_evo.mechanics.analyse`). The default 1e-6 keeps the strain energies
        within 1e-6 of the fully converged ones (measured against 1e-12 on the benchmark
        designs: at most 7e-7), far below any difference between designs that matters, and
        costs a third fewer back-substitutions than 1e-8.
    analysis_max_iter : int
        Back-substitution budget of the second-order iteration per load case.
    supports : str
        The pinned nodes (:data:`grammar_evo.evaluators.supports.SUPPORT_MODES`): the
        boundary curve's corners (the paper's), the outer boundary, every boundary loop, or
        (``"points"``) none but the support points.
    support_points : tuple of (x, y)
        Plan points whose nearest nodes are pinned too.
    support_tolerance : float
        How far (m) the node nearest a support point may be; farther makes the design
        invalid.
    """

    target_faces: int = 500
    boundary: BoundaryCurve = field(default_factory=lambda: square(10.0))
    surface: BezierPatch = field(default_factory=lambda: pillow_patch(10.0, 2.0))
    holes: tuple[BoundaryCurve, ...] = ()
    relax: RelaxConfig = field(default_factory=RelaxConfig)
    pin: str = "none"
    reject_concave: bool = True
    material: Material = STEEL_S235
    inner_section: Section = CHS_114_3X4
    boundary_section: Section = CHS_457_2X6_3
    surface_load: float = 2e3
    point_loads: tuple[tuple[float, float, float], ...] = ((5.0, 5.0, 100e3),)
    shear: bool = False
    second_order: bool = True
    analysis_tol: float = 1e-6
    analysis_max_iter: int = 50
    supports: str = "corners"
    support_points: tuple[tuple[float, float], ...] = ()
    support_tolerance: float = SUPPORT_TOLERANCE

    def __post_init__(self) -> None:
        check_pin(self.pin)
        check_supports(self.supports, self.support_points, self.support_tolerance)
        check_point_loads(self.point_loads)
        if not self.point_loads:
            raise ValueError("point_loads: the point-load case needs at least one point load")


def pillow_config(
    span: float = 10.0,
    height: float = 2.0,
    centre: tuple[float, float] = (5.0, 5.0),
    point_load: float = 100e3,
    **options,
) -> PillowConfig:
    """Return a :class:`PillowConfig` whose square boundary, pillow surface and point load
    (``point_load`` N at the centre, unless ``options`` give ``point_loads``) share one square
    of side ``span`` about ``centre``; ``options`` set the other fields."""
    origin = (centre[0] - span / 2, centre[1] - span / 2)
    options.setdefault("point_loads", ((float(centre[0]), float(centre[1]), point_load),))
    return PillowConfig(
        boundary=square(span, origin), surface=pillow_patch(span, height, origin), **options
    )


class PillowEvaluator(Evaluator):
    """Edge-length disparity and the strain energies under a mesh load and point loads.

    Examples
    --------
    >>> from grammar_evo.evaluators import PillowConfig
    >>> evaluator = ge.PillowEvaluator(PillowConfig(target_faces=16, second_order=False))
    >>> evaluation = evaluator.evaluate(ge.grid(2, 2, size=(10.0, 10.0)))  # on the 10 m square
    >>> evaluation.valid, sorted(evaluation.metrics)
    (True, ['E_M', 'E_P', 'L'])
    """

    metric_names: ClassVar[tuple[str, ...]] = ("L", "E_M", "E_P")
    units: ClassVar[dict[str, str]] = {"L": "-", "E_M": "J", "E_P": "J"}

    def __init__(self, config: PillowConfig | None = None):
        super().__init__(config or PillowConfig())

    def _do(self, mesh: QuadMesh, stages: Stages) -> dict[str, float]:
        cfg = self.config
        if cfg.supports == "corners" and cfg.boundary.corners.size == 0:
            raise InvalidDesign("the boundary curve has no corners to support the frame")
        relaxed = relaxed_plan(mesh, stages, cfg, surface=cfg.surface)
        lifted = relaxed.mesh
        stages.keep("lifted", lifted)
        with stages.stage("metrics"):
            disparity = edge_length_disparity(lifted.vertices, lifted.edges)
        with stages.stage("frame"):
            supports = support_nodes(
                lifted,
                relaxed.corners,
                relaxed.loop,
                cfg.supports,
                cfg.support_points,
                cfg.support_tolerance,
            )
            model, loads, (nodes, shares) = self._frame(lifted, supports)
            result = analyse(
                model,
                loads,
                second_order=cfg.second_order,
                tol=cfg.analysis_tol,
                max_iter=cfg.analysis_max_iter,
            )
        stages.info.update(
            supports=supports.tolist(),
            load_nodes=[n.tolist() for n in nodes],
            load_shares=[w.tolist() for w in shares],
            analysis_iterations=result.iterations.tolist(),
        )
        if not np.all(result.converged):
            case = ("mesh load", "point load")[int(np.flatnonzero(~result.converged)[0])]
            raise InvalidDesign(
                f"second-order analysis under the {case} did not converge in "
                f"{cfg.analysis_max_iter} iterations"
            )
        e_m, e_p = (float(e) for e in result.strain_energy)
        return {"L": disparity, "E_M": e_m, "E_P": e_p}

    def _frame(
        self, lifted, supports: np.ndarray
    ) -> tuple[FrameModel, np.ndarray, tuple[list, list]]:
        """The frame model, its two load cases (2, n, 6) and each point load's nodes and
        shares."""
        cfg = self.config
        n = lifted.n_vertices
        section = np.zeros(lifted.n_edges, dtype=np.int64)
        section[lifted.boundary_edges] = 1
        model = FrameModel.from_sections(
            lifted.vertices,
            lifted.edges,
            support_mask(n, pinned=supports),
            (cfg.inner_section, cfg.boundary_section),
            section,
            cfg.material,
            shear=cfg.shear,
        )
        loads = np.zeros((2, n, 6))
        loads[0, :, 2] = -cfg.surface_load * tributary_areas(lifted.vertices, lifted.faces)
        forces, nodes, shares = nodal_point_loads(lifted, cfg.point_loads)
        loads[1, :, 2] = -forces
        return model, loads, (nodes, shares)
