"""The report of a run directory, read from its store only: ``report.md``, one self-contained
``report.html`` (figures embedded) and a CSV per table (:func:`analysis.document.write_document`).

Sections: the run summary; the design table like the paper's Tables 2 and 3 (metrics
normalised by the maximum, min / max / avg. / st. dev. rows, Pareto and α-Pareto flags); the
scatter matrix of the objectives and the parallel coordinates of the Pareto designs; the
indicators against the exact front, when an enumeration of the same problem is stored beside
the run (see :func:`find_enumeration` and :func:`as_enumerated`); the design explorer (HTML
page) and the pictures of the Pareto designs, rebuilt from their genomes (``designs/``, see
:mod:`analysis.design_sections`); the front (``front.csv``);
the invalid genomes by reason; a search's generations (``generations.csv``); every design
(``designs.csv``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.design_sections import design_sections, problem_of_run, units_of
from analysis.document import Section, markdown_table, run_sections, write_document
from analysis.indicators import exact_front, indicator_row, key_strings
from analysis.publish import staged
from analysis.tables import flag_fronts, front_shares, paper_table
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.evaluators.reasons import REASON_CLASSES, reason_class
from grammar_evo.search.rundir import lock_holder
from grammar_evo.search.store import STORE_NAME, read_table, store_path

REPORT_NAME = "report.md"


def invalid_by_class(invalid: dict[str, int]) -> pd.DataFrame:
    """Invalid genomes counted by the class of their reason, most first, with its meaning."""
    totals: dict[str, int] = {}
    for reason, n in invalid.items():
        code = reason_class(reason)
        totals[code] = totals.get(code, 0) + int(n)
    rows = sorted(totals.items(), key=lambda kv: (-kv[1], kv[0]))
    return pd.DataFrame(
        [(c, n, REASON_CLASSES.get(c, "")) for c, n in rows],
        columns=["class", "genomes", "meaning"],
    )


# how many directories above a run an enumeration may be: a single seed's run directory is
# the output (enumeration in output/enumeration), several seeds' are output/seed-N, and a
# comparison's output/comparison/<method>/seed-N
_ENUMERATION_LEVELS = 3


def front_table(designs: pd.DataFrame, objectives: list[str]) -> pd.DataFrame:
    """The non-dominated valid designs of a designs table (ties kept), by objectives."""
    columns = ["design", *objectives, "generation", "eval_order", "genome"]
    valid = designs[designs["valid"]]
    if valid.empty:
        return valid[columns]
    mask = non_dominated_mask(valid[objectives].to_numpy(dtype=float))
    return valid.loc[mask, columns].sort_values([*objectives, "design"]).reset_index(drop=True)


def find_enumeration(run_dir: str | Path) -> Path | None:
    """Return the run directory of a completed enumeration of the same problem (name and
    parameters) as the run in ``run_dir``: ``enumeration`` in the run directory or in one of
    the three directories above it, the nearest first; None if there is none or the run is
    itself an enumeration.

    Raises
    ------
    ConfigError
        If ``run_dir`` holds no store.
    """
    from grammar_evo.search.enumeration import ENUMERATION_DIR

    run_dir = store_path(run_dir).parent
    run = read_table(run_dir, "run").iloc[0]
    if run["kind"] == "enumeration":
        return None
    for base in [run_dir, *run_dir.resolve().parents[:_ENUMERATION_LEVELS]]:
        candidate = base / ENUMERATION_DIR
        if not (candidate / STORE_NAME).is_file():
            continue
        other = read_table(candidate, "run").iloc[0]
        if (other["kind"], other["status"]) == ("enumeration", "completed") and other["config"][
            "problem"
        ] == run["config"]["problem"]:
            return candidate
    return None


def _by_key(table: pd.DataFrame) -> pd.DataFrame:
    return table.set_index(pd.Index(key_strings(table["key"])))


def as_enumerated(
    table: pd.DataFrame, enumeration: pd.DataFrame, objectives: Sequence[str]
) -> pd.DataFrame:
    """Return a run's design table with each design's validity and objectives as the
    enumeration evaluated it.

    A design's metrics depend slightly on the genome that represents it (its coarse
    geometry), and a search may first meet a design through another genome than the
    enumeration's smallest one: taking the enumeration's values measures every method on
    one evaluation of each design, so that finding every exact Pareto design gives a
    hypervolume ratio of 1.

    Raises
    ------
    ValueError
        If the run holds a design that the enumeration does not.
    """
    reference = _by_key(enumeration)
    keys = key_strings(table["key"])
    missing = sorted(set(keys) - set(reference.index))
    if missing:
        raise ValueError(
            f"the run holds {len(missing)} designs the enumeration does not "
            f"(e.g. key {missing[0]}): another problem?"
        )
    columns = ["valid", *objectives]
    values = reference.loc[keys, columns]
    return table.assign(**{c: values[c].to_numpy() for c in columns})


def largest_deviation(tables, enumeration: pd.DataFrame, objectives: Sequence[str]) -> float:
    """Return the largest relative difference between an objective of a design as a run
    and as the enumeration evaluated it, over the designs valid in both and every run
    table (0 when there is none; absolute where the enumeration's value is 0)."""
    reference = _by_key(enumeration)
    reference = reference[reference["valid"].to_numpy(dtype=bool)]
    worst = 0.0
    for table in tables:
        run = _by_key(table)
        common = run.index[run["valid"].to_numpy(dtype=bool)].intersection(reference.index)
        if len(common) == 0:
            continue
        ours = run.loc[common, list(objectives)].to_numpy(dtype=float)
        theirs = reference.loc[common, list(objectives)].to_numpy(dtype=float)
        scale = np.where(theirs != 0, np.abs(theirs), 1.0)
        worst = max(worst, float(np.max(np.abs(ours - theirs) / scale)))
    return worst


def _normalisable(designs: pd.DataFrame, objectives: list[str]) -> bool:
    """Whether the paper's normalisation by the maximum applies (every maximum positive)."""
    F = designs.loc[designs["valid"], objectives].to_numpy(dtype=float)
    return len(F) == 0 or bool(np.all(F.max(axis=0) > 0))


def _summary(
    run: pd.Series, designs: pd.DataFrame, run_dir: Path, enumeration: Path | None
) -> dict:
    items = {"kind": run["kind"], "problem": run["problem"]}
    if run["kind"] == "search":
        items["seed"] = run["seed"]
    items.update(
        {
            "status": _status(run, run_dir),
            "started": run["started"],
            "ended": run["ended"],
            "sessions": run["sessions"],
            "objectives (minimised)": ", ".join(run["objectives"]),
            "unique designs evaluated": len(designs),
            "valid designs": int(designs["valid"].sum()),
        }
    )
    if run["kind"] == "search":
        termination = run["config"].get("termination") or {}
        items.update(
            {
                "termination": ", ".join(
                    f"{k} = {v}" for k, v in termination.items() if v is not None
                ),
                "generations": run["generations"],
                "pymoo n_eval": run["n_eval"],
                "exact front": "-"
                if enumeration is None
                else os.path.relpath(enumeration, run_dir),
            }
        )
        items.update(_against_space(designs, enumeration, list(run["objectives"])))
    items["versions"] = ", ".join(f"{k} {v}" for k, v in (run["versions"] or {}).items())
    return items


def _against_space(designs: pd.DataFrame, enumeration: Path | None, objectives: list[str]) -> dict:
    """Summary rows putting a search beside its space: the genomes, the designs and the exact
    front of the enumeration when there is one, and how much of them the search evaluated."""
    if designs.empty:
        return {}
    genomes = 2 ** len(designs["genome"].iloc[0])
    if enumeration is None:
        return {
            "space": f"{genomes} genomes; designs not enumerated (grammar-evo enumerate "
            "<config> puts the exact front beside the run)"
        }
    enumerated = read_table(enumeration, "designs")
    keys, _ = exact_front(enumerated, objectives)
    found = set(key_strings(designs["key"])) & set(keys)
    return {
        "space": f"{genomes} genomes, {len(enumerated)} designs (enumerated)",
        "designs evaluated of the space": f"{len(designs)} of {len(enumerated)}",
        "exact front found": f"{len(found)} of {len(keys)} exact Pareto designs",
    }


def _status(run: pd.Series, run_dir: Path) -> str:
    """The run's status and why; a run marked running that no process holds the lock of was
    killed (nothing else leaves a session unrecorded)."""
    if run["status"] == "running" and lock_holder(run_dir) is None:
        return (
            "running when last stored, but no process runs it: it was killed; continue it "
            "with --resume"
        )
    return f"{run['status']} ({run['stop_reason']})"


def _indicators(
    designs: pd.DataFrame, enumeration: pd.DataFrame, objectives: list[str], where: str
) -> Section:
    heading = "Indicators against the exact front"
    try:
        measured = as_enumerated(designs, enumeration, objectives)
    except ValueError as err:  # an enumeration made by another version of the problem
        return Section(heading, (f"None against the enumeration in `{where}`: {err}",))
    valid = measured[measured["valid"]]
    keys, F = exact_front(enumeration, objectives)
    row = indicator_row(valid["key"].tolist(), valid[objectives].to_numpy(dtype=float), keys, F)
    deviation = largest_deviation([designs], enumeration, objectives)
    return Section(
        heading,
        (
            f"Against the exact front of the enumeration in `{where}`, each design's objectives "
            f"as the enumeration evaluated it (this run's differ by {deviation:.3g} at most, "
            "relative: a design's metrics depend slightly on the genome that represents it); "
            "normalised by the exact front's ideal and nadir; hypervolume reference point 1.1 "
            "in every normalised objective.",
            pd.DataFrame([row]),
        ),
    )


def write_run_report(run_dir: str | Path, all_designs: bool = False) -> Path:
    """Write the report of a run directory into it (``report.md``, ``report.html``, a CSV
    per table, the figures as PNG and SVG and the designs' pictures in ``designs/``: the
    Pareto designs', or with ``all_designs`` every design's); return the Markdown file's path.

    The report is written whole first and then moved in, replacing only files a report wrote
    (:mod:`analysis.publish`): a user's ``report.md`` or ``designs.csv`` in the run directory
    makes it refuse, naming the file, before anything is written.

    Raises
    ------
    ConfigError
        If ``run_dir`` holds no store, or a file of the report exists and no report wrote it.
    StoreError
        If the store (or the enumeration's beside it) is damaged.
    """
    run_dir = store_path(run_dir).parent
    with staged(run_dir) as tmp:
        markdown = _write_report(run_dir, tmp, all_designs)
    return run_dir / markdown.name


def _write_report(run_dir: Path, tmp: Path, all_designs: bool = False) -> Path:
    """Write the report of ``run_dir`` into ``tmp`` (links and paths as from ``run_dir``)."""
    run = read_table(run_dir, "run").iloc[0]
    designs = read_table(run_dir, "designs")
    objectives = list(run["objectives"])
    enumeration = find_enumeration(run_dir)
    summary = _summary(run, designs, run_dir, enumeration)
    problem, why = problem_of_run(run["config"])
    units = {} if problem is None else units_of(problem)
    if _normalisable(designs, objectives):
        sections = run_sections(designs, objectives, tmp, summary, units=units)
        if enumeration is not None:
            sections.append(
                _indicators(
                    designs,
                    read_table(enumeration, "designs"),
                    objectives,
                    os.path.relpath(enumeration, run_dir),
                )
            )
    else:
        sections = [
            Section(
                "Run summary",
                (
                    pd.DataFrame(
                        {"item": list(summary), "value": [str(v) for v in summary.values()]}
                    ),
                    "No design table normalised by the maximum, nor figures: an objective's "
                    "maximum over the valid designs is not positive.",
                ),
            )
        ]
    sections += design_sections(designs, objectives, problem, tmp, all_designs, why)
    sections.append(
        Section(
            "Front",
            (
                "The non-dominated valid designs (ties kept); `eval_order`: the design's place in "
                "the order the run evaluated its designs (1 = first).",
                front_table(designs, objectives),
            ),
        )
    )
    if run["invalid"]:
        sections.append(
            Section(
                "Invalid genomes by class",
                (
                    "Each reason's stable class (`grammar_evo.evaluators.reasons`) and why a "
                    "design of that class is invalid.",
                    invalid_by_class(run["invalid"]),
                ),
            )
        )
        sections.append(
            Section(
                "Invalid genomes by reason",
                (pd.DataFrame(sorted(run["invalid"].items()), columns=["reason", "genomes"]),),
            )
        )
    generations = read_table(run_dir, "generations")
    if not generations.empty:
        sections.append(
            Section(
                "Generations",
                (
                    generations[
                        [
                            "generation",
                            "offspring",
                            "n_eval",
                            "unique_designs",
                            "valid_designs",
                            "front_size",
                        ]
                    ],
                ),
            )
        )
    sections.append(
        Section(
            "Designs",
            (
                f"Every design evaluated; the store: `{STORE_NAME}`.",
                designs.drop(columns=["key", "metrics", "geometry", "timings"]),
            ),
        )
    )
    kind = "Search" if run["kind"] == "search" else "Enumeration"
    seed = f", seed {run['seed']}" if run["kind"] == "search" else ""
    files = write_document(
        tmp, f"{kind} of problem {run['problem']}{seed}", sections, name=Path(REPORT_NAME).stem
    )
    return files.markdown


def write_tables(run_dir: str | Path) -> tuple[Path, ...]:
    """Write the paper table and the front shares of a run directory's store as CSV and
    Markdown beside it; return the paths written.

    Raises
    ------
    ConfigError
        If there is no store, or a file to write exists and no report wrote it (then none
        is written: see :mod:`analysis.publish`).
    StoreError
        If the store is damaged.
    """
    run_dir = store_path(run_dir).parent
    objectives = list(read_table(run_dir, "run").iloc[0]["objectives"])
    designs = read_table(run_dir, "designs")
    flagged = flag_fronts(designs, list(objectives))
    out = []
    try:
        table = paper_table(flagged, list(objectives))
    except ValueError as err:  # a metric without a positive maximum cannot be normalised
        table = pd.DataFrame({"note": [f"no normalised table: {err}"]})
    shares = pd.DataFrame([front_shares(flagged)])
    with staged(run_dir) as tmp:
        for name, df, index in (("paper_table", table, True), ("front_shares", shares, False)):
            df.to_csv(tmp / f"{name}.csv", index=index)
            (tmp / f"{name}.md").write_text(markdown_table(df) + "\n")
            out += [run_dir / f"{name}.csv", run_dir / f"{name}.md"]
    return tuple(out)
