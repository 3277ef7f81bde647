"""A stored run as pandas tables, in one call (:func:`load_run`), and the form its genomes take
in CSV files (:func:`csv_table`).

A genome is a string of 0/1 genes (gene 0 first) such as ``001011``; a CSV reader (pandas,
a spreadsheet) takes that for the number 1011. Report CSVs therefore write it with the prefix
:data:`GENOME_PREFIX` (``g001011``), which every reader keeps as text; :func:`genome_from_csv`
takes it off again.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.search.store import read_table, store_path

GENOME_PREFIX = "g"
# columns that hold one genome string, and those that hold a list of them
_GENOME_COLUMNS = ("genome",)
_GENOME_LISTS = ("population_genomes",)


@dataclass(frozen=True)
class RunTables:
    """A stored run as DataFrames (see :mod:`grammar_evo.search.store` for the columns).

    Attributes
    ----------
    run : dict
        The run row: kind, problem, objectives, seed, config, status, dates...
    designs : DataFrame
        One row per evaluated design: ``design`` id, ``key`` (hex), ``genome`` (str), validity,
        reason, one column per objective, then each other metric as a column of its own (a
        metric named like another column gets the prefix ``metric_``), generation,
        ``eval_order``...
    front : DataFrame
        The non-dominated valid designs (ties kept), by objectives, then design id.
    generations : DataFrame
        One row per completed generation (empty for an enumeration).
    genomes : DataFrame
        Every genome seen (str) and its design id, or the reason it decodes to none.
    """

    run: dict[str, Any]
    designs: pd.DataFrame
    front: pd.DataFrame
    generations: pd.DataFrame
    genomes: pd.DataFrame

    @property
    def objectives(self) -> list[str]:
        return list(self.run["objectives"])


def _designs(table: pd.DataFrame, objectives: list[str]) -> pd.DataFrame:
    out = table.drop(columns=["metrics"]).assign(
        key=[bytes(k).hex() for k in table["key"]], genome=table["genome"].astype(str)
    )
    names = sorted({n for m in table["metrics"] for n in m} - set(objectives))
    for name in names:
        column = name if name not in out.columns else f"metric_{name}"
        out[column] = [float(m.get(name, np.nan)) for m in table["metrics"]]
    return out


def _front(designs: pd.DataFrame, objectives: list[str]) -> pd.DataFrame:
    valid = designs[designs["valid"]]
    if valid.empty:
        return valid.reset_index(drop=True)
    mask = non_dominated_mask(valid[objectives].to_numpy(dtype=float))
    return valid[mask].sort_values([*objectives, "design"]).reset_index(drop=True)


def load_run(path: str | Path) -> RunTables:
    """Return the tables of the run stored in ``path`` (a run directory or its
    ``results.sqlite``) as pandas DataFrames, genomes as strings.

    Raises
    ------
    ConfigError
        If there is no store at ``path``.
    StoreError
        If the store is damaged.

    Examples
    --------
    >>> import tempfile
    >>> config = ge.parse_config({"problem": {"name": "toy"}, "output": tempfile.mkdtemp(),
    ...                           "executor": {"kind": "serial"}, "algorithm": {"pop_size": 4},
    ...                           "termination": {"generations": 2}})
    >>> run = ge.load_run(ge.run_search(config).run_dir)
    >>> run.objectives
    ['faces', 'singular', 'inv_length']
    >>> run.designs["genome"].map(len).unique().tolist()  # strings of 10 genes, zeros kept
    [10]
    >>> len(run.generations), run.front["valid"].all()
    (2, np.True_)
    """
    path = store_path(path)
    run = read_table(path, "run").iloc[0].to_dict()
    objectives = list(run["objectives"])
    designs = _designs(read_table(path, "designs"), objectives)
    genomes = read_table(path, "genomes").assign(
        key=lambda t: [None if k is None else bytes(k).hex() for k in t["key"]]
    )
    return RunTables(
        run, designs, _front(designs, objectives), read_table(path, "generations"), genomes
    )


def genome_to_csv(genome: str) -> str:
    """A genome as a CSV cell: :data:`GENOME_PREFIX` and its genes (``001011`` →
    ``g001011``)."""
    return f"{GENOME_PREFIX}{genome}"


def genome_from_csv(cell: str) -> str:
    """The inverse of :func:`genome_to_csv`.

    Raises
    ------
    ValueError
        If ``cell`` is not :data:`GENOME_PREFIX` followed by 0/1 genes.
    """
    text = str(cell)
    genes = text[len(GENOME_PREFIX) :]
    if not text.startswith(GENOME_PREFIX) or not genes or set(genes) - {"0", "1"}:
        raise ValueError(f"{cell!r} is not a genome cell ({GENOME_PREFIX!r} and 0/1 genes)")
    return genes


def csv_table(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with its genome columns (``genome``, lists in ``population_genomes``) as
    CSV cells (:func:`genome_to_csv`); other columns unchanged."""
    changes = {}
    for name in _GENOME_COLUMNS:
        if name in table.columns:
            changes[name] = [
                v if v is None or v != v else genome_to_csv(str(v)) for v in table[name]
            ]
    for name in _GENOME_LISTS:
        if name in table.columns:
            changes[name] = [
                [genome_to_csv(str(g)) for g in v] if isinstance(v, list) else v
                for v in table[name]
            ]
    return table.assign(**changes) if changes else table
