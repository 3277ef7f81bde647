"""The geometry pipeline: a coarse mesh densified, relaxed on its boundary curve, lifted onto
a surface or form-found, planarised, and measured (Oval et al., sections 3.1 and 3.2)."""

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.areas import face_areas, signed_plan_areas, tributary_areas
from grammar_evo.geometry.boundary import coarse_corners, place_boundary
from grammar_evo.geometry.curves import BoundaryCurve, Ellipse, Polygon, rectangle, square
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify, densify_to, strip_density
from grammar_evo.geometry.fdm import FDMResult, force_density
from grammar_evo.geometry.metrics import (
    area_weighted_mean,
    corner_angles,
    edge_length_disparity,
    edge_lengths,
    face_curvatures,
    face_skewnesses,
    panel_metrics,
)
from grammar_evo.geometry.planarise import PlanariseConfig, PlanariseResult, planarise
from grammar_evo.geometry.relax import RelaxConfig, RelaxResult, orientation_defects, relax
from grammar_evo.geometry.surface import BezierPatch, pillow_patch

__all__ = [
    "BezierPatch",
    "BoundaryCurve",
    "DenseMesh",
    "Ellipse",
    "FDMResult",
    "GeometryError",
    "PlanariseConfig",
    "PlanariseResult",
    "Polygon",
    "RelaxConfig",
    "RelaxResult",
    "area_weighted_mean",
    "coarse_corners",
    "corner_angles",
    "densify",
    "densify_to",
    "edge_length_disparity",
    "edge_lengths",
    "face_areas",
    "face_curvatures",
    "face_skewnesses",
    "force_density",
    "orientation_defects",
    "panel_metrics",
    "pillow_patch",
    "place_boundary",
    "planarise",
    "rectangle",
    "relax",
    "signed_plan_areas",
    "square",
    "strip_density",
    "tributary_areas",
]
