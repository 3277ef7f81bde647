"""grammar_evo: evolutionary multi-objective design of quad-mesh pattern topologies.

``import grammar_evo as ge`` gives the core objects and functions: the mesh and its I/O, the two
rules of the strip grammar, isomorphism and keys, density reduction, the similarity algebra,
design spaces and decoding, the evaluators, configs, and running a search or an enumeration.
The search names load pymoo and pandas on first use (PEP 562), so importing the package stays
cheap. Every layer is also a subpackage (``ge.mesh``, ``ge.grammar``, ..., ``ge.search``).

Examples
--------
>>> import grammar_evo as ge
>>> mesh = ge.grid(3, 2)
>>> ge.is_isomorphic(ge.delete_strips(mesh, [0]).mesh, ge.grid(2, 2))
True
"""

import importlib as _importlib
from importlib.metadata import PackageNotFoundError as _PackageNotFoundError
from importlib.metadata import version as _version

from grammar_evo.algebra import distance, hybrids, intermediary, intersection, union
from grammar_evo.config import load_config, parse_config
from grammar_evo.design import (
    DesignProblem,
    DesignSpace,
    decode,
    design_id,
    get_problem,
    non_dominated_mask,
    problem_names,
    strip_groups,
)
from grammar_evo.errors import ConfigError, GrammarEvoError, MeshError
from grammar_evo.evaluators import GridshellEvaluator, PillowEvaluator
from grammar_evo.grammar import add_strip, add_strips, delete_strips, reduce_density
from grammar_evo.mesh import (
    QuadMesh,
    annulus,
    canonical_key,
    find_strips,
    grid,
    is_isomorphic,
    pole_disc,
    read_compas_json,
    write_compas_json,
    write_obj,
)

try:
    __version__ = _version("grammar_evo")
except _PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

# Loaded on first access: the search needs pymoo and pandas (about half a second more).
_LAZY = {
    "load_run": "grammar_evo.search.results",
    "run_enumeration": "grammar_evo.search.enumeration",
    "run_experiment": "grammar_evo.search.runner",
    "run_search": "grammar_evo.search.runner",
}
_SUBPACKAGES = frozenset(
    {
        "algebra",
        "config",
        "demo",
        "design",
        "errors",
        "evaluators",
        "geometry",
        "grammar",
        "linalg",
        "mechanics",
        "mesh",
        "runtime",
        "search",
    }
)


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(_importlib.import_module(_LAZY[name]), name)
    elif name in _SUBPACKAGES:
        value = _importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY, *_SUBPACKAGES})


__all__ = [
    "ConfigError",
    "DesignProblem",
    "DesignSpace",
    "GrammarEvoError",
    "GridshellEvaluator",
    "MeshError",
    "PillowEvaluator",
    "QuadMesh",
    "__version__",
    "add_strip",
    "add_strips",
    "annulus",
    "canonical_key",
    "decode",
    "delete_strips",
    "design_id",
    "distance",
    "find_strips",
    "get_problem",
    "grid",
    "hybrids",
    "intermediary",
    "intersection",
    "is_isomorphic",
    "load_config",
    "load_run",
    "non_dominated_mask",
    "parse_config",
    "pole_disc",
    "problem_names",
    "read_compas_json",
    "reduce_density",
    "run_enumeration",
    "run_experiment",
    "run_search",
    "strip_groups",
    "union",
    "write_compas_json",
    "write_obj",
]
