"""Figures of a run and of a comparison (matplotlib, Agg): a scatter matrix of the objectives
with the exact and the found fronts, parallel coordinates of the Pareto designs, anytime
indicator curves with seed bands and a similarity map of the designs. Each function writes a
PNG and an SVG beside ``path`` (its suffix is replaced) and returns both paths."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from analysis.comparison_tables import anytime_bands  # noqa: E402
from analysis.indicators import INDICATORS, key_strings  # noqa: E402
from analysis.similarity import check_distances, classical_mds  # noqa: E402
from grammar_evo.design.pareto import non_dominated_mask  # noqa: E402

GREY, EXACT, FOUND = "#b0b0b0", "#d62728", "#1f77b4"
LABELS = {
    "hv_ratio": "hypervolume ratio",
    "igd_plus": "IGD+",
    "epsilon": "additive ε",
    "recall": "recall of the exact front",
}
# marker and colour of the special meshes of a similarity map (others: plain designs)
ROLES = {
    "input": ("s", "#2ca02c"),
    "submesh": ("v", "#9467bd"),
    "supermesh": ("^", "#ff7f0e"),
    "pareto": ("o", FOUND),
}
MARKERS = ("x", "+", "1", "2", "3", "4")
# above this many valid designs, a scatter matrix names only the found fronts' designs
MAX_NAMED = 60


def axis_label(name: str, units: Mapping[str, str] | None) -> str:
    """An objective's axis label with its unit, ``name [unit]``; ``[?]`` when the evaluator
    declares none."""
    unit = (units or {}).get(name)
    return f"{name} [{unit}]" if unit else f"{name} [?]"


def save_figure(fig, path: str | Path) -> list[Path]:
    """Write ``fig`` as PNG and SVG beside ``path``, close it and return both paths."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for suffix in (".png", ".svg"):
        out = path.with_suffix(suffix)
        fig.savefig(out, dpi=110, bbox_inches="tight")
        written.append(out)
    plt.close(fig)
    return written


def _valid(table: pd.DataFrame, objectives: Sequence[str]) -> pd.DataFrame:
    missing = [c for c in ("key", "valid", *objectives) if c not in table.columns]
    if missing:
        raise ValueError(f"the design table lacks the columns {missing}")
    if not objectives:
        raise ValueError("no objectives to draw")
    valid = table[table["valid"].astype(bool)]
    return valid.assign(key=key_strings(valid["key"]))


def _found_fronts(valid: pd.DataFrame, F: np.ndarray, found_keys) -> dict[str, np.ndarray]:
    """Label → mask of the non-dominated designs among each found set."""
    sets = dict(found_keys) if isinstance(found_keys, Mapping) else {"found front": found_keys}
    fronts = {}
    for label, keys in sets.items():
        found = valid["key"].isin(set(key_strings(keys))).to_numpy()
        front = np.zeros(len(valid), dtype=bool)
        if found.any():
            front[np.flatnonzero(found)[non_dominated_mask(F[found])]] = True
        fronts[str(label)] = front
    return fronts


def scatter_matrix(
    table: pd.DataFrame,
    objectives: Sequence[str],
    exact_keys,
    found_keys,
    path: str | Path,
    units: Mapping[str, str] | None = None,
) -> list[Path]:
    """Draw every pair of objectives of the valid designs of ``table`` (grey), the exact
    front (``exact_keys``, red rings; None when there is none: then it is neither drawn nor
    in the legend) and the front of the found designs (the non-dominated ones among
    ``found_keys``, crosses; a mapping label → keys draws one front per label, e.g. per
    method); histograms on the diagonal. Each point is labelled by its ``design`` id (only
    the found fronts' above :data:`MAX_NAMED` designs); axes carry ``units`` (name → unit).

    Raises
    ------
    ValueError
        If a column is missing or there are no objectives.
    """
    valid = _valid(table, objectives)
    F = valid[list(objectives)].to_numpy(dtype=float)
    exact_set = set() if exact_keys is None else set(key_strings(exact_keys))
    exact = valid["key"].isin(exact_set).to_numpy()
    fronts = _found_fronts(valid, F, found_keys)
    colours = plt.get_cmap("tab10")
    named = _named(valid, fronts)
    m = len(objectives)
    fig, axes = plt.subplots(m, m, figsize=(2.6 * m + 0.6, 2.6 * m + 0.3), squeeze=False)
    for i in range(m):
        for j in range(m):
            ax = axes[i, j]
            ax.tick_params(labelsize=6)
            if i == j:
                ax.hist(F[:, i], bins=min(20, max(len(F), 1)), color=GREY)
            else:
                ax.scatter(F[:, j], F[:, i], s=8, c=GREY, label="designs")
                if exact_keys is not None:
                    ax.scatter(
                        F[exact, j],
                        F[exact, i],
                        s=40,
                        facecolors="none",
                        edgecolors=EXACT,
                        label="exact front",
                    )
                for k, (label, front) in enumerate(fronts.items()):
                    ax.scatter(
                        F[front, j],
                        F[front, i],
                        s=22,
                        c=[colours(k % 10)],
                        marker=MARKERS[k % len(MARKERS)],
                        label=label,
                    )
                for r in np.flatnonzero(named):
                    ax.annotate(
                        valid["design"].iat[r],
                        (F[r, j], F[r, i]),
                        xytext=(2, 2),
                        textcoords="offset points",
                        fontsize=4.5,
                        color="#333333",
                    )
            if i == m - 1:
                ax.set_xlabel(axis_label(objectives[j], units), fontsize=7)
            if j == 0:
                ax.set_ylabel(axis_label(objectives[i], units), fontsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    if m > 1:
        handles, labels = axes[1, 0].get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="lower center",
            bbox_to_anchor=(0.5, 0.93),
            ncol=len(labels),
            fontsize=7,
            frameon=False,
        )
    sizes = ", ".join(f"{label}: {int(f.sum())}" for label, f in fronts.items())
    exact_size = "" if exact_keys is None else f", exact front: {int(exact.sum())}"
    fig.suptitle(
        f"{len(valid)} valid designs{exact_size}, {sizes}"
        + ("" if named.all() else "; ids of the fronts' designs"),
        fontsize=8,
        y=0.99,
    )
    return save_figure(fig, path)


def _named(valid: pd.DataFrame, fronts: Mapping[str, np.ndarray]) -> np.ndarray:
    """Which valid designs a scatter matrix labels by id: all of them up to
    :data:`MAX_NAMED`, else those of a found front (none without a ``design`` column)."""
    if "design" not in valid.columns:
        return np.zeros(len(valid), dtype=bool)
    if len(valid) <= MAX_NAMED:
        return np.ones(len(valid), dtype=bool)
    return np.logical_or.reduce([*fronts.values(), np.zeros(len(valid), dtype=bool)])


def parallel_coordinates(
    table: pd.DataFrame,
    objectives: Sequence[str],
    path: str | Path,
    pareto: str = "pareto",
    label: str = "design",
    units: Mapping[str, str] | None = None,
) -> list[Path]:
    """Draw the Pareto designs (column ``pareto``; computed if absent) across the objectives,
    each scaled to [0, 1] between its minimum and maximum over the valid designs (0 best),
    the other valid designs faint, each Pareto line labelled by column ``label``; each axis
    is named with its unit (``units``) and its range.

    Raises
    ------
    ValueError
        If a column is missing or there are no objectives.
    """
    valid = _valid(table, objectives)
    F = valid[list(objectives)].to_numpy(dtype=float)
    if pareto in valid.columns:
        front = valid[pareto].to_numpy(dtype=bool)
    else:
        front = non_dominated_mask(F) if len(F) else np.zeros(0, dtype=bool)
    lo, hi = (F.min(axis=0), F.max(axis=0)) if len(F) else (0.0, 1.0)
    span = np.where(hi > lo, hi - lo, 1.0)
    scaled = (F - lo) / span
    x = np.arange(len(objectives))
    fig, ax = plt.subplots(figsize=(1.6 * len(objectives) + 2.5, 3.6))
    ax.add_collection(
        LineCollection(
            [np.column_stack([x, y]) for y in scaled[~front]],
            colors=GREY,
            linewidths=0.6,
            alpha=0.5,
        )
    )
    names = (
        valid[label].astype(str).to_numpy()
        if label in valid.columns
        else np.arange(len(valid)).astype(str)
    )
    colours = plt.get_cmap("tab10")
    for k, (y, name) in enumerate(zip(scaled[front], names[front], strict=True)):
        ax.plot(x, y, marker="o", ms=3, lw=1.4, color=colours(k % 10), label=name)
    ranges = [
        f"{axis_label(n, units)}\n{lo[k]:.3g} to {hi[k]:.3g}" if len(F) else axis_label(n, units)
        for k, n in enumerate(objectives)
    ]
    ax.set_xticks(x, ranges, fontsize=7)
    ax.set_xlim(-0.2, max(len(objectives) - 1, 0) + 0.2)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("normalised (0 = best valid, 1 = worst)", fontsize=7)
    ax.set_title(f"{int(front.sum())} Pareto designs of {len(valid)}", fontsize=8)
    if front.any():
        ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    return save_figure(fig, path)


def anytime_curves(
    curves: pd.DataFrame,
    path: str | Path,
    indicators: Sequence[str] = INDICATORS,
    enumeration: float | None = None,
) -> list[Path]:
    """Draw each indicator against the unique-evaluation budget: per method the median over
    seeds and the interquartile band, one panel per indicator; ``enumeration`` (the number
    of unique designs) is marked as a dashed line. Infinite values (nothing found yet) are
    left out.

    Raises
    ------
    ValueError
        If ``curves`` (an :func:`analysis.anytime.anytime_runs` frame) lacks a column.
    """
    bands = anytime_bands(curves, indicators)
    fig, axes = plt.subplots(
        1, len(indicators), figsize=(3.2 * len(indicators), 2.8), squeeze=False
    )
    colours = plt.get_cmap("tab10")
    for ax, name in zip(axes[0], indicators, strict=True):
        for k, (method, band) in enumerate(bands.groupby("method", sort=False)):
            x = band["budget"].to_numpy(dtype=float)
            v = band[[f"{name}_q25", f"{name}_median", f"{name}_q75"]].to_numpy(dtype=float)
            v = np.where(np.isfinite(v), v, np.nan)
            ax.fill_between(x, v[:, 0], v[:, 2], color=colours(k % 10), alpha=0.25, linewidth=0)
            ax.plot(x, v[:, 1], color=colours(k % 10), lw=1.4, label=str(method))
        if enumeration is not None:
            ax.axvline(enumeration, color="k", ls="--", lw=0.8, label="enumeration")
        ax.set_xlabel("unique evaluations", fontsize=8)
        ax.set_title(LABELS.get(name, name), fontsize=9)
        ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return save_figure(fig, path)


def similarity_map(
    distances,
    labels: Sequence[str],
    marks: Mapping[int, str] | None,
    path: str | Path,
    links: bool = True,
) -> list[Path]:
    """Place designs in the plane by classical MDS of their distance matrix, labelled,
    with the meshes of ``marks`` (index → role: "input", "submesh", "supermesh", "pareto"
    or any other legend text) drawn distinctly and, with ``links``, a line between every
    pair at the smallest positive distance (one step apart). Designs at distance 0
    (isomorphic) share one place and one label.

    Raises
    ------
    ValueError
        If ``distances`` is not a distance matrix or the labels or marks do not fit it.
    """
    D = check_distances(distances)
    n = len(D)
    if len(labels) != n:
        raise ValueError(f"{len(labels)} labels for {n} designs")
    marks = dict(marks or {})
    bad = [i for i in marks if not 0 <= i < n]
    if bad:
        raise ValueError(f"marks name designs {bad} outside 0..{n - 1}")
    xy = classical_mds(D, 2)
    fig, ax = plt.subplots(figsize=(5.5, 5.0))
    positive = D[D > 0]
    if links and positive.size:
        i, j = np.nonzero(np.triu(np.equal(D, positive.min())))
        ax.add_collection(
            LineCollection(np.stack([xy[i], xy[j]], axis=1), colors=GREY, linewidths=0.7, zorder=1)
        )
    plain = [k for k in range(n) if k not in marks]
    ax.scatter(xy[plain, 0], xy[plain, 1], s=28, c="#404040", zorder=2, label="design")
    for role in dict.fromkeys(marks.values()):
        idx = [k for k, r in marks.items() if r == role]
        marker, colour = ROLES.get(role, ("D", "#8c564b"))
        ax.scatter(xy[idx, 0], xy[idx, 1], s=70, marker=marker, c=colour, zorder=3, label=role)
    for k in range(n):
        same = np.flatnonzero(D[k] == 0)  # isomorphic designs share a place and a label
        if same[0] == k:
            ax.annotate(
                ", ".join(str(labels[j]) for j in same),
                xy[k],
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=7,
            )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title("designs placed by topological distance (classical MDS)", fontsize=8)
    ax.legend(fontsize=7, frameon=False, loc="best")
    return save_figure(fig, path)
