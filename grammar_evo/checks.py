"""Checks of TOML tables: unknown keys, value types and choices, each error naming the key.

Shared by the experiment config (:mod:`grammar_evo.config`) and the problem schema
(:mod:`grammar_evo.spec.schema`).
"""

from __future__ import annotations

from typing import Any

from grammar_evo.errors import ConfigError


def check_keys(where: str, section: dict, allowed: set[str] | frozenset[str]) -> None:
    """Raise a ConfigError naming the first key of ``section`` not in ``allowed``."""
    unknown = sorted(set(section) - allowed)
    if unknown:
        raise ConfigError(
            f"{where}: unknown key {unknown[0]!r}; allowed keys: {', '.join(sorted(allowed))}"
        )


def typed_value(section: dict, where: str, key: str, kind: type | tuple, default: Any) -> Any:
    """Return ``section[key]`` (``default`` if absent); raise a ConfigError naming
    ``where key`` if it is not of ``kind``."""
    if key not in section:
        return default
    value = section[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    # bool is an int in Python, but `pop_size = true` is a mistake, not 1
    if isinstance(value, bool) and bool not in kinds or not isinstance(value, kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise ConfigError(f"{where} {key} must be {names}, got {value!r}")
    return value


def choice_value(
    section: dict, where: str, key: str, allowed: tuple[str, ...], default: str
) -> str:
    """Return the string ``section[key]``; raise a ConfigError naming ``where key`` if it is
    not one of ``allowed``."""
    value = typed_value(section, where, key, str, default)
    if value not in allowed:
        raise ConfigError(f"{where} {key} must be one of {', '.join(allowed)}, got {value!r}")
    return value
