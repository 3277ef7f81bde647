"""A basic Markdown and CSV report of a run directory, read from its store only.

Deliberately small: a fuller HTML report with figures can replace :func:`write_report`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.pareto import non_dominated_mask
from grammar_evo.store import read_table, store_path

REPORT_NAME = "report.md"
_MAX_ROWS = 60


def markdown_table(df: pd.DataFrame, index: bool = False, digits: int = 4) -> str:
    """A DataFrame as a GitHub Markdown table (numbers to ``digits`` significant digits)."""
    if index:
        df = df.reset_index()

    def cell(v) -> str:
        if isinstance(v, float | np.floating):
            return "" if math.isnan(v) else f"{v:.{digits}g}"
        return "" if v is None else str(v).replace("|", "\\|")

    lines = ["| " + " | ".join(str(c) for c in df.columns) + " |",
             "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |"
              for row in df.itertuples(index=False)]
    return "\n".join(lines)


def front_table(designs: pd.DataFrame, objectives: list[str]) -> pd.DataFrame:
    """The non-dominated valid designs of a designs table (ties kept), by first objective."""
    valid = designs[designs["valid"]]
    if valid.empty:
        return valid[["design", *objectives, "generation"]]
    mask = non_dominated_mask(valid[objectives].to_numpy(dtype=float))
    front = valid.loc[mask, ["design", *objectives, "generation", "genome"]]
    return front.sort_values([*objectives, "design"]).reset_index(drop=True)


def write_report(run_dir: str | Path) -> Path:
    """Write ``report.md``, ``designs.csv`` and ``front.csv`` (and ``generations.csv`` for a
    search) into ``run_dir``; return the report's path.

    Raises
    ------
    ConfigError
        If ``run_dir`` holds no store.
    """
    run_dir = store_path(run_dir).parent
    run = read_table(run_dir, "run").iloc[0]
    designs = read_table(run_dir, "designs")
    generations = read_table(run_dir, "generations")
    objectives = list(run["objectives"])
    front = front_table(designs, objectives)
    flat = designs.drop(columns=["key", "metrics", "geometry", "timings"])
    flat.to_csv(run_dir / "designs.csv", index=False)
    front.to_csv(run_dir / "front.csv", index=False)
    lines = [
        f"# {run['kind'].capitalize()} of problem `{run['problem']}`"
        + (f", seed {run['seed']}" if run["seed"] is not None and not pd.isna(run["seed"])
           else ""),
        "",
        f"- status: {run['status']} ({run['stop_reason']})",
        f"- started {run['started']}, ended {run['ended']}, sessions: {run['sessions']}",
        f"- objectives (minimised): {', '.join(objectives)}",
        f"- unique designs evaluated: {len(designs)} ({int(designs['valid'].sum())} valid)",
        f"- front: {len(front)} designs",
    ]
    if run["kind"] == "search":
        lines += [f"- generations: {run['generations']}, pymoo n_eval: {run['n_eval']}"]
    versions = ", ".join(f"{k} {v}" for k, v in (run["versions"] or {}).items())
    lines += [f"- versions: {versions}", ""]
    if run["invalid"]:
        table = pd.DataFrame(sorted(run["invalid"].items()), columns=["reason", "genomes"])
        lines += ["## Invalid genomes by reason", "", markdown_table(table), ""]
    lines += ["## Front", "", markdown_table(front.drop(columns=["genome"])), ""]
    if not generations.empty:
        gens = generations[["generation", "offspring", "n_eval", "unique_designs",
                            "valid_designs", "front_size"]]
        gens.to_csv(run_dir / "generations.csv", index=False)
        shown = gens if len(gens) <= _MAX_ROWS else gens.iloc[:: math.ceil(len(gens) / _MAX_ROWS)]
        lines += ["## Generations", "", markdown_table(shown), ""]
    lines += ["Files: `designs.csv` (every design), `front.csv`"
              + (", `generations.csv`" if not generations.empty else "")
              + f"; the store: `{store_path(run_dir).name}`.", ""]
    path = run_dir / REPORT_NAME
    path.write_text("\n".join(lines))
    return path
