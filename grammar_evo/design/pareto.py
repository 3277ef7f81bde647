"""Pareto utilities for minimisation: non-dominated filter, α-Pareto, normalisations."""

from __future__ import annotations

import numpy as np


def _objectives(F) -> np.ndarray:
    F = np.asarray(F, dtype=float)
    if F.ndim != 2:
        raise ValueError(f"objectives must be an (n designs, m objectives) array, got {F.shape}")
    return F


def alpha_dominates(F_y: np.ndarray, F_x: np.ndarray, alpha: float = 1.0) -> np.ndarray:
    """Return the boolean matrix D with D[i, j] = design i α-dominates design j.

    y α-dominates x when f_k(y) ≤ α·f_k(x) for every objective k and < for at least one;
    α = 1 is plain Pareto dominance.
    """
    a = np.asarray(F_y, dtype=float)[:, None, :]
    b = alpha * np.asarray(F_x, dtype=float)[None, :, :]
    return np.all(a <= b, axis=2) & np.any(a < b, axis=2)


def alpha_pareto_mask(F, alpha: float = 1.0) -> np.ndarray:
    """Return the mask of designs that no other design α-dominates.

    With α = 1 this is the non-dominated set; designs with equal objectives are all kept.
    """
    F = _objectives(F)
    if not 0 < alpha <= 1:
        raise ValueError(f"alpha must be in (0, 1], got {alpha}")
    dom = alpha_dominates(F, F, alpha)
    np.fill_diagonal(dom, False)
    return ~dom.any(axis=0)


def non_dominated_mask(F) -> np.ndarray:
    """Return the mask of the non-dominated designs (ties kept).

    Examples
    --------
    >>> ge.non_dominated_mask([[1, 2], [2, 1], [2, 2], [1, 2]]).tolist()
    [True, True, False, True]
    """
    return alpha_pareto_mask(F, 1.0)


def normalise_by_max(F) -> np.ndarray:
    """Divide each objective by its maximum (the paper's tables).

    Raises
    ------
    ValueError
        If an objective's maximum is not positive.
    """
    F = _objectives(F)
    top = F.max(axis=0)
    if np.any(top <= 0):
        raise ValueError(f"normalising by the maximum needs positive maxima, got {top.tolist()}")
    return F / top


def normalise_by_front(F, ideal, nadir) -> np.ndarray:
    """Map objectives so that ``ideal`` → 0 and ``nadir`` → 1 (a degenerate range → 1)."""
    F = _objectives(F)
    ideal = np.asarray(ideal, dtype=float)
    span = np.asarray(nadir, dtype=float) - ideal
    span = np.where(span > 0, span, 1.0)
    return (F - ideal) / span
