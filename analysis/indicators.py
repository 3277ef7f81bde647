"""Quality indicators of a found set of designs against the exact Pareto front (minimisation).

Every distance-based indicator works in the space normalised by the exact front's ideal and
nadir points (:func:`grammar_evo.design.pareto.normalise_by_front`), so that objectives of different
units weigh alike: the exact front then spans [0, 1] in every objective. An objective that is
constant on the exact front has no span; it is then only shifted, not scaled (see
:func:`~grammar_evo.design.pareto.normalise_by_front`).

The found set may hold dominated designs: the hypervolume, IGD+ and the additive ε indicator
only see its non-dominated part, and an exact Pareto design found is on that part too.

An empty found set (no valid design yet) has hypervolume ratio 0, recall 0, and IGD+ and ε
equal to ``inf`` (no design is infinitely far from the front), never NaN, so medians over seeds
stay defined (see :func:`analysis.comparison_tables.quantile`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd
from pymoo.indicators.hv import HV

from grammar_evo.design.pareto import non_dominated_mask, normalise_by_front

INDICATORS = ("hv_ratio", "igd_plus", "epsilon", "recall")
# the reference point of the hypervolume: the nadir plus this share of the front's range
REFERENCE_MARGIN = 0.1


def key_string(key) -> str:
    """A design key as a hex string (stores hold bytes, tables hold hex)."""
    if isinstance(key, bytes | bytearray | memoryview):
        return bytes(key).hex()
    if isinstance(key, str):
        return key
    raise TypeError(f"a design key must be bytes or a hex string, got {type(key).__name__}")


def key_strings(keys: Iterable) -> list[str]:
    """Design keys as hex strings, in order."""
    return [key_string(k) for k in keys]


def _points(F, m: int | None = None, name: str = "objectives") -> np.ndarray:
    F = np.asarray(F, dtype=float)
    if F.size == 0 and m is not None:
        return F.reshape(0, m)
    if F.ndim != 2:
        raise ValueError(f"{name} must be an (n designs, m objectives) array, got {F.shape}")
    if m is not None and F.shape[1] != m:
        raise ValueError(f"{name} have {F.shape[1]} objectives, the exact front has {m}")
    if not np.all(np.isfinite(F)):
        raise ValueError(f"{name} must be finite (drop invalid designs first)")
    return F


def _exact(exact_F) -> np.ndarray:
    E = _points(exact_F, name="exact front objectives")
    if len(E) == 0:
        raise ValueError("the exact front is empty")
    return E


def front_bounds(exact_F) -> tuple[np.ndarray, np.ndarray]:
    """Return the ideal (minimum) and nadir (maximum) points of the exact front.

    Raises
    ------
    ValueError
        If the front is empty or not an (n, m) array of finite values.
    """
    E = _exact(exact_F)
    return E.min(axis=0), E.max(axis=0)


def normalise_against_front(
    found_F, exact_F, ideal=None, nadir=None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the found and exact objectives normalised by ``ideal`` and ``nadir`` (default:
    the exact front's own).

    Raises
    ------
    ValueError
        If the front is empty, the shapes disagree or a value is not finite.
    """
    E = _exact(exact_F)
    A = _points(found_F, E.shape[1], "found objectives")
    lo, hi = front_bounds(E)
    ideal = lo if ideal is None else np.asarray(ideal, dtype=float)
    nadir = hi if nadir is None else np.asarray(nadir, dtype=float)
    for name, p in (("ideal", ideal), ("nadir", nadir)):
        if p.shape != (E.shape[1],):
            raise ValueError(f"{name} must have {E.shape[1]} values, got shape {p.shape}")
    return normalise_by_front(A, ideal, nadir), normalise_by_front(E, ideal, nadir)


def hypervolume(F, ref) -> float:
    """Return the hypervolume dominated by the points ``F`` and bounded by ``ref`` (points not
    strictly better than ``ref`` in every objective add nothing); 0 for no points."""
    ref = np.asarray(ref, dtype=float)
    F = _points(F, len(ref))
    inside = F[np.all(np.less(F, ref), axis=1)]
    if len(inside) == 0:
        return 0.0
    return float(HV(ref_point=ref)(inside[non_dominated_mask(inside)]))


def hypervolume_ratio(found_F, exact_F, ideal=None, nadir=None) -> float:
    """Return HV(found) / HV(exact front), both normalised by the exact front's ``ideal`` and
    ``nadir`` (default: the front's own), with the reference point 1.1 in every normalised
    objective (the nadir plus 10 % of the range). 1 when the front is found, 0 for an empty
    found set; above 1 only if the found set dominates the "exact" front."""
    A, E = normalise_against_front(found_F, exact_F, ideal, nadir)
    ref = np.full(E.shape[1], 1.0 + REFERENCE_MARGIN)
    return hypervolume(A, ref) / hypervolume(E, ref)


def igd_plus(found_F, exact_F, ideal=None, nadir=None) -> float:
    """Return IGD+ (Ishibuchi et al. 2015) of the found set against the exact front, in the
    normalised space: the mean over exact points z of min over found a of
    ‖max(a − z, 0)‖₂. 0 when the front is found, ``inf`` for an empty found set."""
    A, E = normalise_against_front(found_F, exact_F, ideal, nadir)
    if len(A) == 0:
        return float("inf")
    return float(plus_distances(A, E).min(axis=0).mean())


def additive_epsilon(found_F, exact_F, ideal=None, nadir=None) -> float:
    """Return the additive ε indicator in the normalised space: the smallest ε such that every
    exact point z is weakly dominated by some found point translated by −ε, i.e.
    max over z of min over a of max_k (a_k − z_k). 0 when the front is found, ``inf`` for an
    empty found set."""
    A, E = normalise_against_front(found_F, exact_F, ideal, nadir)
    if len(A) == 0:
        return float("inf")
    return float(epsilon_gaps(A, E).min(axis=0).max())


def plus_distances(A: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Return the (len(A), len(E)) matrix of IGD+ distances ‖max(a − z, 0)‖₂."""
    return np.linalg.norm(np.maximum(A[:, None, :] - E[None, :, :], 0.0), axis=2)


def epsilon_gaps(A: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Return the (len(A), len(E)) matrix of max_k (a_k − z_k)."""
    return (A[:, None, :] - E[None, :, :]).max(axis=2)


def recall(found_keys: Iterable, exact_keys: Iterable) -> float:
    """Return |found ∩ exact| / |exact| over design keys (bytes or hex strings).

    Raises
    ------
    ValueError
        If there are no exact keys.
    """
    exact = set(key_strings(exact_keys))
    if not exact:
        raise ValueError("the exact front has no design keys")
    return len(exact.intersection(key_strings(found_keys))) / len(exact)


def indicator_row(
    found_keys: Sequence, found_F, exact_keys: Sequence, exact_F, ideal=None, nadir=None
) -> dict[str, float]:
    """Return every indicator of :data:`INDICATORS` and ``found`` (the number of found
    designs) as a dict; ``found_F`` holds the objectives of the valid found designs, one row
    per key of ``found_keys``.

    Raises
    ------
    ValueError
        If the keys and objective rows disagree in number, or as the indicators do.
    """
    n_found = 0 if np.size(found_F) == 0 else len(np.asarray(found_F))
    if len(found_keys) != n_found:
        raise ValueError(f"{len(found_keys)} found keys but {n_found} found objective rows")
    if len(exact_keys) != len(np.asarray(exact_F)):
        raise ValueError(
            f"{len(exact_keys)} exact keys but {len(np.asarray(exact_F))} exact objective rows"
        )
    args = (found_F, exact_F, ideal, nadir)
    return {
        "hv_ratio": hypervolume_ratio(*args),
        "igd_plus": igd_plus(*args),
        "epsilon": additive_epsilon(*args),
        "recall": recall(found_keys, exact_keys),
        "found": len(found_keys),
    }


def exact_front(table: pd.DataFrame, objectives: Sequence[str]) -> tuple[list[str], np.ndarray]:
    """Return the keys (hex) and objectives of the non-dominated valid designs of a complete
    design table (an enumeration's), ties kept.

    Raises
    ------
    ValueError
        If a column is missing or no design is valid.
    """
    missing = [c for c in ("key", "valid", *objectives) if c not in table.columns]
    if missing:
        raise ValueError(f"the design table lacks the columns {missing}")
    valid = table[table["valid"].astype(bool)]
    if valid.empty:
        raise ValueError("the design table has no valid design: no exact front")
    F = valid[list(objectives)].to_numpy(dtype=float)
    mask = non_dominated_mask(F)
    return key_strings(valid["key"][mask]), F[mask]
