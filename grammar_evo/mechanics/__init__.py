"""Structural mechanics: cross-sections and a 3D Euler–Bernoulli frame solver."""

from grammar_evo.mechanics.frame import (
    DOF_NAMES,
    AnalysisError,
    Assembly,
    FrameModel,
    FrameModelError,
    FrameResult,
    analyse,
    assemble,
    factorise,
    point_load,
    support_mask,
    surface_load,
)
from grammar_evo.mechanics.sections import (
    CHS_114_3X4,
    CHS_457_2X6_3,
    STEEL_S235,
    Material,
    Section,
    circular_hollow_section,
)

__all__ = [
    "CHS_114_3X4",
    "CHS_457_2X6_3",
    "DOF_NAMES",
    "STEEL_S235",
    "AnalysisError",
    "Assembly",
    "FrameModel",
    "FrameModelError",
    "FrameResult",
    "Material",
    "Section",
    "analyse",
    "assemble",
    "circular_hollow_section",
    "factorise",
    "point_load",
    "support_mask",
    "surface_load",
]
