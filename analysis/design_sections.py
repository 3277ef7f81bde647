"""The report sections that show a run's designs: the design explorer (interactive, HTML page
only: :mod:`analysis.interactive`) and the pictures of each design (:mod:`analysis.drawings`),
rebuilt from the store's genomes and the problem's name and parameters
(:mod:`analysis.designs`).

By default the Pareto designs are pictured (at most :data:`MAX_PICTURED`, the first by design
id); ``all_designs`` pictures every design of the table, each evaluated again, which takes an
evaluation's time per design.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.designs import rebuild_design  # noqa: E402
from analysis.document import Section  # noqa: E402
from analysis.drawings import design_figure_png  # noqa: E402
from analysis.interactive import explorer, picture_name  # noqa: E402
from grammar_evo.design.pareto import non_dominated_mask  # noqa: E402
from grammar_evo.design.problem import DesignProblem  # noqa: E402
from grammar_evo.design.registry import get_problem  # noqa: E402
from grammar_evo.errors import ConfigError  # noqa: E402

MAX_PICTURED = 24
PICTURES_DIR = "designs"


def run_problem(config: Mapping) -> DesignProblem:
    """Build the problem of a stored run from its config (``problem``: name and params).

    Raises
    ------
    ConfigError
        If the config names no problem, or the problem is not registered or refuses its
        parameters.
    """
    problem = config.get("problem") if isinstance(config, Mapping) else None
    if not isinstance(problem, Mapping) or "name" not in problem:
        raise ConfigError(f"the run's config names no problem: {config!r}")
    return get_problem(str(problem["name"]), **dict(problem.get("params") or {}))


def units_of(problem: DesignProblem) -> dict[str, str]:
    """The units of the problem's metrics, as its evaluator declares them (may be empty)."""
    return {str(k): str(v) for k, v in (getattr(problem.evaluator, "units", None) or {}).items()}


def with_pareto(designs: pd.DataFrame, objectives: Sequence[str]) -> pd.DataFrame:
    """``designs`` with a ``pareto`` column: the valid designs no valid design dominates."""
    valid = designs["valid"].to_numpy(dtype=bool)
    pareto = np.zeros(len(designs), dtype=bool)
    if valid.any():
        pareto[valid] = non_dominated_mask(
            designs.loc[valid, list(objectives)].to_numpy(dtype=float)
        )
    return designs.assign(pareto=pareto)


def pictured_designs(
    flagged: pd.DataFrame, all_designs: bool = False, limit: int = MAX_PICTURED
) -> tuple[pd.DataFrame, str]:
    """The rows of a flagged design table to picture, and a sentence saying which they are:
    every design with ``all_designs``, else the Pareto designs (at most ``limit``)."""
    if all_designs:
        return flagged.sort_values("design"), f"every design ({len(flagged)})"
    front = flagged[flagged["pareto"]].sort_values("design")
    if len(front) <= limit:
        return front, f"the {len(front)} Pareto designs"
    return front.head(limit), (
        f"{limit} of the {len(front)} Pareto designs (the first by design id)"
    )


def _title(row: pd.Series, objectives: Sequence[str], units: Mapping[str, str]) -> str:
    values = ", ".join(
        f"{n} {row[n]:.4g}" + (f" {units[n]}" if units.get(n, "-") != "-" else "")
        for n in objectives
        if pd.notna(row[n])
    )
    flag = ", Pareto" if row.get("pareto", False) else ""
    state = "" if row["valid"] else f", invalid: {row.get('reason')}"
    return f"design {row['design']} (genome {row['genome']}{flag}{state})\n{values}"


def problem_of_run(config: Mapping) -> tuple[DesignProblem | None, str]:
    """The problem of a stored run (:func:`run_problem`), or None and why it cannot be
    built (a problem not registered here, or parameters it refuses)."""
    try:
        return run_problem(config), ""
    except ConfigError as err:
        return None, str(err)


def design_sections(
    designs: pd.DataFrame,
    objectives: Sequence[str],
    problem: DesignProblem | None,
    out_dir: str | Path,
    all_designs: bool = False,
    why: str = "",
) -> list[Section]:
    """Return the sections "Design explorer" and "Design pictures" of a report: the explorer over
    ``designs`` (a store's design table), and the pictures of the designs
    :func:`pictured_designs` chooses, written into ``out_dir/designs``; without a
    ``problem`` (``why`` says why there is none) the explorer only.

    Raises
    ------
    ValueError
        If a stored genome does not fit the problem's design space.
    """
    units = {} if problem is None else units_of(problem)
    flagged = with_pareto(designs, objectives)
    chosen, which = pictured_designs(flagged, all_designs)
    out = Path(out_dir) / PICTURES_DIR
    figures: list[Path] = []
    notes = []
    for _, row in chosen.iterrows() if problem is not None else ():
        item = rebuild_design(problem, str(row["design"]), str(row["genome"]))
        if item.note:
            notes.append(f"- design {item.design}: {item.note}")
        figures.append(
            design_figure_png(item, out / picture_name(item.design), _title(row, objectives, units))
        )
    plt.close("all")
    if problem is None:
        text = f"No pictures of the designs: the run's problem cannot be built here ({why})."
    else:
        text = (
            f"The pictures of {which}, each decoded from its genome and evaluated again: "
            "left, its coarse topology in plan (edges black, boundary red, singular "
            "vertices marked by kind, each strip through its rungs' midpoints in the "
            "colour of its strip group, the gene that keeps it); middle, its dense "
            "geometry as a shaded axonometric view (true scale); right, in plan coloured "
            "by height."
        )
        if not all_designs:
            text += " `grammar-evo report RUN --all-designs` pictures every design."
    if notes:
        text += "\n\n" + "\n".join(notes)
    explorer_text = (
        "Choose the objectives to plot, type metric ranges to filter the "
        "designs; point at a design (a dot labelled by its id, or a line) to see "
        "its pictures and metrics, click it to keep them. Pareto designs in "
        "blue; lower is better in every objective."
    )
    pictured = list(chosen["design"]) if problem is not None else []
    return [
        Section("Design explorer", (explorer_text, explorer(flagged, objectives, units, pictured))),
        Section("Design pictures", (text, *figures)),
    ]
