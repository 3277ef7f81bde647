"""Problems defined by data: the ``[problem]`` schema of an experiment config (inputs or a
supermesh, strip groups, evaluator, plan boundary, surface, structure, objectives) and the
builder that turns it into a :class:`~grammar_evo.design.problem.DesignProblem`."""

from grammar_evo.spec.build import build_problem, problem_of
from grammar_evo.spec.schema import ProblemSpec, is_spec, parse_problem_spec, spec_from_dict

__all__ = [
    "ProblemSpec",
    "build_problem",
    "is_spec",
    "parse_problem_spec",
    "problem_of",
    "spec_from_dict",
]
