"""Design spaces: genomes over the symmetric strip groups of a supermesh, decoding to designs,
design problems (a space, an evaluator, objectives), the problem registry, design identifiers
and Pareto filtering."""

from grammar_evo.design.groups import strip_groups
from grammar_evo.design.identity import design_id
from grammar_evo.design.pareto import alpha_pareto_mask, non_dominated_mask
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem, problem_names
from grammar_evo.design.space import (
    Design,
    DesignSpace,
    as_genome,
    decode,
    genome_index,
    genome_string,
    parse_genome,
)

__all__ = [
    "Design",
    "DesignProblem",
    "DesignSpace",
    "alpha_pareto_mask",
    "as_genome",
    "decode",
    "design_id",
    "genome_index",
    "genome_string",
    "get_problem",
    "non_dominated_mask",
    "parse_genome",
    "problem_names",
    "strip_groups",
]
