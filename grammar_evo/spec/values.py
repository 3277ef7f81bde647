"""Typed values of the ``[problem]`` tables: sub-tables, finite numbers, plan points; each
error a :class:`~grammar_evo.errors.ConfigError` naming the key (and the entry's index)."""

from __future__ import annotations

import math
from typing import Any

from grammar_evo.checks import typed_value
from grammar_evo.errors import ConfigError


def table(section: dict, name: str) -> dict:
    """The sub-table ``[problem.<name>]`` (empty if absent).

    Raises
    ------
    ConfigError
        If it is not a table.
    """
    value = section.get(name, {})
    if not isinstance(value, dict):
        raise ConfigError(f"[problem.{name}] must be a table, got {value!r}")
    return value


def number(
    section: dict, where: str, key: str, default: float | None, positive: bool = False
) -> float | None:
    """``section[key]`` as a float (``default`` if absent).

    Raises
    ------
    ConfigError
        Naming ``where key`` if it is not a finite (and, with ``positive``, positive) number.
    """
    value = typed_value(section, where, key, (int, float), default)
    if value is None:
        return None
    if not math.isfinite(value) or (positive and value <= 0):
        kind = "a positive, finite number" if positive else "a finite number"
        raise ConfigError(f"{where} {key} must be {kind}, got {value}")
    return float(value)


def is_finite_number(value: Any) -> bool:
    """Whether ``value`` is an int or float (not a bool) and finite."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def point(value: Any, where: str, dim: int = 2) -> tuple[float, ...]:
    """``value`` as a tuple of ``dim`` floats.

    Raises
    ------
    ConfigError
        Naming ``where`` if it is not a list of ``dim`` finite numbers.
    """
    if not isinstance(value, list) or len(value) != dim or not all(map(is_finite_number, value)):
        raise ConfigError(f"{where} must be a list of {dim} finite numbers, got {value!r}")
    return tuple(float(x) for x in value)


def points(section: dict, where: str, key: str, dim: int = 2) -> tuple[tuple[float, ...], ...]:
    """``section[key]``, a list of points (empty if absent), each checked by :func:`point`
    under the name ``where key[i]``."""
    value = typed_value(section, where, key, list, [])
    return tuple(point(p, f"{where} {key}[{i}]", dim) for i, p in enumerate(value))
