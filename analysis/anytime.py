"""Anytime indicators: the quality of what a run has found after each unique evaluation.

A run's design table has one row per unique design with its 1-based ``eval_order`` (the
number of unique evaluations made when it was evaluated; designs of one batch may share it),
``valid``, ``key`` and the objective columns. At budget b the run has found the valid designs
with ``eval_order <= b``. Past a run's last evaluation its values stay as they were, and the
``evaluations`` column says how many evaluations it really made.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from analysis.indicators import (
    INDICATORS,
    REFERENCE_MARGIN,
    epsilon_gaps,
    hypervolume,
    key_strings,
    normalise_against_front,
    plus_distances,
)

RUN_COLUMNS = ("key", "eval_order", "valid")


def _check_table(table: pd.DataFrame, objectives: Sequence[str]) -> None:
    missing = [c for c in (*RUN_COLUMNS, *objectives) if c not in table.columns]
    if missing:
        raise ValueError(f"the run table lacks the columns {missing}")
    order = table["eval_order"].to_numpy(dtype=float)
    if np.any(~np.isfinite(order)) or np.any(order < 1):
        raise ValueError("eval_order must be a finite 1-based count of unique evaluations")


def ordered_run(table: pd.DataFrame, objectives: Sequence[str]) -> pd.DataFrame:
    """Return a run table's rows by evaluation order, each key (as hex) once, at its first
    evaluation.

    Raises
    ------
    ValueError
        If a column is missing or an ``eval_order`` is not a positive count.
    """
    _check_table(table, objectives)
    out = table.assign(key=key_strings(table["key"]))
    out = out.sort_values("eval_order", kind="stable").drop_duplicates("key")
    return out.reset_index(drop=True)


def eval_order_from_generations(designs: pd.DataFrame, column: str = "generation") -> pd.DataFrame:
    """Return a copy of a search's design table with ``eval_order``: the number of unique
    designs evaluated by the end of each row's generation (a store keeps no finer order).

    Raises
    ------
    ValueError
        If the column is missing or holds a missing value.
    """
    if column not in designs.columns:
        raise ValueError(f"the design table lacks the column {column!r}")
    gen = designs[column]
    if gen.isna().any():
        raise ValueError(f"column {column!r} has missing values: no evaluation order")
    per_generation = gen.value_counts().sort_index().cumsum()
    return designs.assign(eval_order=gen.map(per_generation).to_numpy(dtype=int))


def _hypervolume_prefixes(points: np.ndarray, valid: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Hypervolume of the first i rows for i = 1..n, recomputed only when the front changes."""
    out = np.zeros(len(points))
    front = np.empty((0, points.shape[1]))
    hv = 0.0
    for i, (p, ok) in enumerate(zip(points, valid, strict=True)):
        # a point outside the reference box or weakly dominated leaves the volume as it is
        if ok and np.all(p < ref) and not np.any(np.all(front <= p, axis=1)):
            front = np.vstack([front[~np.all(p <= front, axis=1)], p])
            hv = hypervolume(front, ref)
        out[i] = hv
    return out


def anytime_indicators(
    table: pd.DataFrame,
    objectives: Sequence[str],
    exact_keys: Sequence,
    exact_F,
    budgets=None,
    ideal=None,
    nadir=None,
) -> pd.DataFrame:
    """Return the indicators of a run at each budget.

    Parameters
    ----------
    table : DataFrame
        The run's designs (see the module docstring); invalid rows may have NaN objectives.
    objectives : sequence of str
    exact_keys, exact_F
        The exact Pareto designs' keys (bytes or hex) and objectives.
    budgets : sequence of int, optional
        Numbers of unique evaluations; default: every distinct ``eval_order`` of the run.
    ideal, nadir : array, optional
        Normalisation points; default: the exact front's.

    Returns
    -------
    DataFrame
        Columns ``budget``, ``evaluations`` (designs evaluated within the budget),
        ``valid`` (valid ones), and :data:`~analysis.indicators.INDICATORS`.

    Raises
    ------
    ValueError
        If a column is missing, an order is not a positive count, or a budget is negative.
    """
    rows = ordered_run(table, objectives)
    valid = rows["valid"].to_numpy(dtype=bool)
    F = rows[list(objectives)].to_numpy(dtype=float, copy=True)
    F[~valid] = 0.0  # placeholders: invalid rows are masked out below
    A, E = normalise_against_front(F, exact_F, ideal, nadir)
    exact = set(key_strings(exact_keys))
    if len(exact) == 0:
        raise ValueError("the exact front has no design keys")

    # running minima over the found rows of each exact point's distance: prefix i → row i
    plus = np.where(valid[:, None], plus_distances(A, E), np.inf)
    gaps = np.where(valid[:, None], epsilon_gaps(A, E), np.inf)
    start = np.full((1, len(E)), np.inf)
    igd = np.vstack([start, np.minimum.accumulate(plus, axis=0)]).mean(axis=1)
    eps = np.vstack([start, np.minimum.accumulate(gaps, axis=0)]).max(axis=1)
    hits = valid & rows["key"].isin(exact).to_numpy()
    rec = np.concatenate([[0], np.cumsum(hits)]) / len(exact)
    ref = np.full(E.shape[1], 1.0 + REFERENCE_MARGIN)
    hv = np.concatenate([[0.0], _hypervolume_prefixes(A, valid, ref)]) / hypervolume(E, ref)
    n_valid = np.concatenate([[0], np.cumsum(valid)])

    order = rows["eval_order"].to_numpy(dtype=float)
    if budgets is None:
        budgets = np.unique(order).astype(int)
    budgets = np.asarray(budgets)
    if budgets.ndim != 1 or np.any(budgets < 0):
        raise ValueError("budgets must be a 1-d sequence of non-negative evaluation counts")
    n = np.searchsorted(order, budgets, side="right")
    values = dict(zip(INDICATORS, (hv[n], igd[n], eps[n], rec[n]), strict=True))
    return pd.DataFrame({"budget": budgets, "evaluations": n, "valid": n_valid[n], **values})


def evaluations_to_recall(table: pd.DataFrame, exact_keys: Sequence, level: float = 1.0) -> float:
    """Return the budget at which a run's recall first reaches ``level`` (``inf`` if never).

    Raises
    ------
    ValueError
        If ``level`` is not in (0, 1], a column is missing or there are no exact keys.
    """
    if not 0 < level <= 1:
        raise ValueError(f"level must be in (0, 1], got {level}")
    rows = ordered_run(table, ())
    exact = set(key_strings(exact_keys))
    if not exact:
        raise ValueError("the exact front has no design keys")
    hits = rows.loc[rows["valid"].astype(bool) & rows["key"].isin(exact), "eval_order"]
    # float tolerance: level * |exact| may be a hair above the integer it stands for
    needed = int(np.ceil(level * len(exact) - 1e-9))
    return float(hits.iloc[needed - 1]) if len(hits) >= needed else float("inf")


def anytime_runs(
    runs: Mapping[tuple[str, int], pd.DataFrame],
    objectives: Sequence[str],
    exact_keys: Sequence,
    exact_F,
    budgets=None,
    ideal=None,
    nadir=None,
) -> pd.DataFrame:
    """Return the anytime indicators of several runs, keyed by (method, seed), on one budget
    grid (default: 1 to the largest ``eval_order`` of any run), with ``method`` and ``seed``
    columns first.

    Raises
    ------
    ValueError
        If there are no runs, or as :func:`anytime_indicators`.
    """
    if not runs:
        raise ValueError("no runs to compare")
    if budgets is None:
        top = max(int(t["eval_order"].max()) if len(t) else 0 for t in runs.values())
        budgets = np.arange(1, max(top, 1) + 1)
    frames = []
    for (method, seed), table in runs.items():
        curve = anytime_indicators(table, objectives, exact_keys, exact_F, budgets, ideal, nadir)
        frames.append(curve.assign(method=method, seed=seed))
    out = pd.concat(frames, ignore_index=True)
    return out[["method", "seed", *[c for c in out.columns if c not in ("method", "seed")]]]
