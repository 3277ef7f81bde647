"""Design tables like the paper's Tables 2 and 3, as pandas DataFrames."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from grammar_evo.design.pareto import alpha_pareto_mask, normalise_by_max

ALPHA = 0.95


def flag_fronts(table: pd.DataFrame, metrics: Sequence[str], alpha: float = ALPHA) -> pd.DataFrame:
    """Return ``table`` with normalised metrics (``<metric>_norm``, by the maximum over valid
    designs) and ``pareto`` / ``alpha_pareto`` flags; invalid designs get NaN and False."""
    out = table.copy()
    valid = out["valid"].to_numpy(dtype=bool)
    F = out.loc[valid, list(metrics)].to_numpy(dtype=float)
    norm = np.full((len(out), len(metrics)), np.nan)
    pareto = np.zeros(len(out), dtype=bool)
    alpha_front = np.zeros(len(out), dtype=bool)
    if len(F):
        norm[valid] = normalise_by_max(F)
        pareto[valid] = alpha_pareto_mask(F, 1.0)
        alpha_front[valid] = alpha_pareto_mask(F, alpha)
    for j, m in enumerate(metrics):
        out[f"{m}_norm"] = norm[:, j]
    out["pareto"] = pareto
    out["alpha_pareto"] = alpha_front
    return out


def summary_rows(table: pd.DataFrame, metrics: Sequence[str]) -> pd.DataFrame:
    """The paper's min / max / avg / st. dev. rows of the normalised metrics (valid designs)."""
    cols = [f"{m}_norm" for m in metrics]
    valid = table.loc[table["valid"], cols]
    rows = {
        "min.": valid.min(),
        "max.": valid.max(),
        "avg.": valid.mean(),
        "st. dev.": valid.std(ddof=0),
    }
    return pd.DataFrame(rows).T[cols]


def front_shares(table: pd.DataFrame) -> dict[str, float]:
    """Counts and shares of the Pareto and α-Pareto designs among the valid designs."""
    n = int(table["valid"].sum())
    p = int(table["pareto"].sum())
    a = int(table["alpha_pareto"].sum())
    return {
        "designs": n,
        "pareto": p,
        "pareto_share": p / n if n else float("nan"),
        "alpha_pareto": a,
        "alpha_pareto_share": a / n if n else float("nan"),
    }


def paper_table(table: pd.DataFrame, metrics: Sequence[str], decimals: int = 2) -> pd.DataFrame:
    """The normalised metrics of the valid designs followed by the summary rows."""
    cols = [f"{m}_norm" for m in metrics]
    body = table.loc[table["valid"], ["design", *cols, "pareto", "alpha_pareto"]]
    body = body.set_index("design")
    stats = summary_rows(table, metrics)
    return pd.concat([body, stats]).round(decimals)
