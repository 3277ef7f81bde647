"""Comparison of methods over seeds: median and interquartile range of each indicator, with the
exhaustive enumeration as the reference row."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from analysis.anytime import evaluations_to_recall, ordered_run
from analysis.indicators import INDICATORS, indicator_row

# what the comparison summarises per method, besides the indicators
COUNTS = ("evaluations", "valid")
STATS = (*COUNTS, *INDICATORS, "evals_to_recall")
ENUMERATION = "enumeration"


def quantile(values, q: float):
    """Return the ``q`` quantile (linear interpolation) of the non-NaN values along the last
    axis (a float for 1-d input); ``inf`` orders last and an interpolation touching it is
    ``inf`` (numpy gives NaN there). NaN where no value is left.

    Raises
    ------
    ValueError
        If ``q`` is not in [0, 1].
    """
    if not 0 <= q <= 1:
        raise ValueError(f"q must be in [0, 1], got {q}")
    x = np.sort(np.asarray(values, dtype=float), axis=-1)  # NaN sorts last
    count = (~np.isnan(x)).sum(axis=-1)
    h = np.maximum(count - 1, 0) * q
    lo = np.floor(h).astype(int)[..., None]
    hi = np.ceil(h).astype(int)[..., None]
    a = np.take_along_axis(x, lo, axis=-1)[..., 0]
    b = np.take_along_axis(x, hi, axis=-1)[..., 0]
    t = h - np.floor(h)
    with np.errstate(invalid="ignore"):
        # the weighted form keeps an infinite end infinite; equal ends need no weights
        mixed = np.where(np.isfinite(a) & np.isfinite(b), a + t * (b - a), (1 - t) * a + t * b)
    out = np.where((a == b) | (t == 0), a, mixed)
    out = np.where(count > 0, out, np.nan)
    return float(out) if out.ndim == 0 else out


def final_indicators(
    runs: Mapping[tuple[str, int], pd.DataFrame],
    objectives: Sequence[str],
    exact_keys: Sequence,
    exact_F,
    ideal=None,
    nadir=None,
    budget: int | None = None,
) -> pd.DataFrame:
    """Return one row per run, keyed by (method, seed), with its unique ``evaluations``, its
    ``valid`` designs, every indicator at its end, and ``evals_to_recall`` (the budget at
    which it had found every exact Pareto design, ``inf`` if it never did).

    Each run table needs the columns ``key``, ``eval_order``, ``valid`` and the objectives.
    With ``budget``, each run is cut at ``eval_order <= budget`` first: searches stop at the
    end of a generation, so their final counts overshoot a budget by different amounts.

    Raises
    ------
    ValueError
        If there are no runs or a run table lacks a column.
    """
    if not runs:
        raise ValueError("no runs to compare")
    rows = []
    for (method, seed), table in runs.items():
        ordered = ordered_run(table, objectives)
        if budget is not None:
            ordered = ordered[ordered["eval_order"] <= budget]
        found = ordered[ordered["valid"].astype(bool)]
        row = indicator_row(
            found["key"].tolist(),
            found[list(objectives)].to_numpy(float),
            exact_keys,
            exact_F,
            ideal,
            nadir,
        )
        row.pop("found")
        rows.append(
            {
                "method": method,
                "seed": seed,
                "evaluations": len(ordered),
                "valid": len(found),
                **row,
                "evals_to_recall": evaluations_to_recall(ordered, exact_keys),
            }
        )
    return pd.DataFrame(rows)


def enumeration_reference(table: pd.DataFrame) -> dict[str, float]:
    """The reference row of an exhaustive enumeration's design table: it finds the exact front
    by definition, after evaluating every unique design once (invalid ones cost an evaluation
    too, so they count)."""
    n = len(table)
    return {
        "method": ENUMERATION,
        "seed": 0,
        "evaluations": n,
        "valid": int(table["valid"].astype(bool).sum()),
        "hv_ratio": 1.0,
        "igd_plus": 0.0,
        "epsilon": 0.0,
        "recall": 1.0,
        "evals_to_recall": float(n),
    }


def comparison_table(finals: pd.DataFrame, reference: Mapping | None = None) -> pd.DataFrame:
    """Return one row per method (in order of appearance, the reference last) with ``runs``,
    ``full_recall`` (runs that found every exact Pareto design) and, for each of
    :data:`STATS`, its median and quartiles over the runs (``<stat>_median``, ``<stat>_q25``,
    ``<stat>_q75``).

    Parameters
    ----------
    finals : DataFrame
        :func:`final_indicators` rows (columns ``method``, ``seed`` and :data:`STATS`).
    reference : mapping, optional
        :func:`enumeration_reference`, shown as a method with one run.

    Raises
    ------
    ValueError
        If a column is missing or there are no rows.
    """
    missing = [c for c in ("method", *STATS) if c not in finals.columns]
    if missing:
        raise ValueError(f"the final indicators lack the columns {missing}")
    frames = [finals] if reference is None else [finals, pd.DataFrame([dict(reference)])]
    data = pd.concat(frames, ignore_index=True)
    if data.empty:
        raise ValueError("no runs to compare")
    rows = []
    for method, group in data.groupby("method", sort=False):
        row = {
            "method": method,
            "runs": len(group),
            "full_recall": int((group["recall"] >= 1).sum()),
        }
        for stat in STATS:
            values = group[stat].to_numpy(dtype=float)
            row[f"{stat}_median"] = quantile(values, 0.5)
            row[f"{stat}_q25"] = quantile(values, 0.25)
            row[f"{stat}_q75"] = quantile(values, 0.75)
        rows.append(row)
    return pd.DataFrame(rows)


def _cell(median: float, lo: float, hi: float, digits: int) -> str:
    text = f"{median:.{digits}g}"
    return text if lo == hi == median else f"{text} [{lo:.{digits}g}, {hi:.{digits}g}]"


def format_comparison(table: pd.DataFrame, digits: int = 3) -> pd.DataFrame:
    """Return the comparison table for reading: one column per statistic, each cell
    "median [q25, q75]" (the median alone when the quartiles equal it)."""
    out = table[["method", "runs", "full_recall"]].copy()
    for stat in STATS:
        out[stat] = [
            _cell(m, lo, hi, digits)
            for m, lo, hi in zip(
                table[f"{stat}_median"], table[f"{stat}_q25"], table[f"{stat}_q75"], strict=True
            )
        ]
    return out


def anytime_bands(curves: pd.DataFrame, indicators: Sequence[str] = INDICATORS) -> pd.DataFrame:
    """Return the median and quartiles over seeds of each indicator per (method, budget) of
    :func:`analysis.anytime.anytime_runs` curves: columns ``method``, ``budget`` and
    ``<indicator>_median``, ``_q25``, ``_q75``.

    Raises
    ------
    ValueError
        If a column is missing.
    """
    missing = [c for c in ("method", "seed", "budget", *indicators) if c not in curves.columns]
    if missing:
        raise ValueError(f"the anytime curves lack the columns {missing}")
    wide = curves.pivot_table(
        index=["method", "budget"],
        columns="seed",
        values=list(indicators),
        aggfunc="first",
        dropna=False,
        sort=False,
    )
    out = wide.index.to_frame(index=False)
    for name in indicators:
        values = wide[name].to_numpy(dtype=float)
        for label, q in (("median", 0.5), ("q25", 0.25), ("q75", 0.75)):
            out[f"{name}_{label}"] = quantile(values, q)
    return out
