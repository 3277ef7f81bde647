"""Design problems by name.

A problem is a function ``build(**params) -> DesignProblem`` registered under the entry-point
group ``grammar_evo.problems``: the project's own problems (``problems/``) and any plug-in
package's are found the same way, and the library never imports them by name.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points

from grammar_evo.design.problem import DesignProblem
from grammar_evo.errors import ConfigError

GROUP = "grammar_evo.problems"


def problem_builders() -> dict[str, Callable[..., DesignProblem]]:
    """The registered problem builders by name (loaded lazily: values are entry points)."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def problem_names() -> list[str]:
    """The names of the registered problems, sorted.

    Examples
    --------
    >>> {"gridshell", "pillow", "toy"} <= set(ge.problem_names())
    True
    """
    return sorted(problem_builders())


def get_problem(name: str, **params) -> DesignProblem:
    """Build the registered problem ``name`` with its parameters.

    Raises
    ------
    ConfigError
        If no problem of that name is registered, or a parameter is not accepted.

    Examples
    --------
    >>> ge.get_problem("toy", teeth=3).space.n_genes
    9
    """
    builders = problem_builders()
    if name not in builders:
        raise ConfigError(
            f"problem must be one of {sorted(builders)}, got {name!r} (problems "
            f"register under the entry-point group {GROUP!r})"
        )
    build = builders[name].load()
    try:
        return build(**params)
    except TypeError as err:
        raise ConfigError(f"problem {name!r}: bad parameters {params}: {err}") from err
