"""Structural evaluators: a coarse mesh (a design) in, its metrics out."""

from grammar_evo.evaluators.core import Evaluator, InvalidDesign, Stages
from grammar_evo.evaluators.gridshell import GridshellConfig, GridshellEvaluator
from grammar_evo.evaluators.pillow import PillowConfig, PillowEvaluator, pillow_config
from grammar_evo.evaluators.result import Evaluation

__all__ = [
    "Evaluation",
    "Evaluator",
    "GridshellConfig",
    "GridshellEvaluator",
    "InvalidDesign",
    "PillowConfig",
    "PillowEvaluator",
    "Stages",
    "pillow_config",
]
