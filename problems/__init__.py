"""The design problems, by name."""

from __future__ import annotations

from collections.abc import Callable

from grammar_evo.errors import ConfigError
from grammar_evo.problem import DesignProblem


def _toy(**params) -> DesignProblem:
    from problems.toy import build_toy

    return build_toy(**params)


def _gridshell(**params) -> DesignProblem:
    from problems.catalog import build_gridshell

    return build_gridshell(**params)


def _pillow(**params) -> DesignProblem:
    from problems.catalog import build_pillow

    return build_pillow(**params)


def _scale(**params) -> DesignProblem:
    from problems.scale import build_scale

    return build_scale(**params)


PROBLEMS: dict[str, Callable[..., DesignProblem]] = {
    "gridshell": _gridshell,
    "pillow": _pillow,
    "scale": _scale,
    "toy": _toy,
}


def get_problem(name: str, **params) -> DesignProblem:
    """Build a problem by name with its parameters.

    Raises
    ------
    ConfigError
        If the name is unknown or a parameter is not accepted.
    """
    if name not in PROBLEMS:
        raise ConfigError(f"problem must be one of {sorted(PROBLEMS)}, got {name!r}")
    try:
        return PROBLEMS[name](**params)
    except TypeError as err:
        raise ConfigError(f"problem {name!r}: bad parameters {params}: {err}") from err
