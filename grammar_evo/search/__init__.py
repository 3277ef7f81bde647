"""Evolutionary search of a design space with pymoo: cache, duplicates by key, store, resume.

Main entry points: :func:`run_search` / :func:`run_experiment` (a config's seeds),
:func:`run_enumeration` (the exhaustive baseline), and :class:`DesignSearchProblem` to drive
any pymoo algorithm directly. Reports are the application's (:mod:`analysis.run_report`).
"""

from grammar_evo.search.algorithms import RandomSearch, make_algorithm
from grammar_evo.search.cache import Decoded, Evaluations
from grammar_evo.search.duplicates import KeyDuplicateElimination
from grammar_evo.search.enumeration import EnumerationResult, run_enumeration
from grammar_evo.search.operators import Operators, make_operators
from grammar_evo.search.problem import INVALID_OBJECTIVE, DesignSearchProblem
from grammar_evo.search.records import Record, RecordTask
from grammar_evo.search.runner import SearchResult, run_experiment, run_search
from grammar_evo.search.termination import UniqueEvaluations, make_termination

__all__ = [
    "INVALID_OBJECTIVE",
    "Decoded",
    "DesignSearchProblem",
    "EnumerationResult",
    "Evaluations",
    "KeyDuplicateElimination",
    "Operators",
    "RandomSearch",
    "Record",
    "RecordTask",
    "SearchResult",
    "UniqueEvaluations",
    "make_algorithm",
    "make_operators",
    "make_termination",
    "run_enumeration",
    "run_experiment",
    "run_search",
]
