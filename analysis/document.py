"""Reports as Markdown, one self-contained HTML file and CSV tables.

A report is a title and a list of sections, each a heading and content items: DataFrames
(written as CSV too), text (Markdown-ish: paragraphs, "- " lists, `code`), and figure files
(paths; a PNG and an SVG of one stem make one figure). The HTML embeds every image as base64,
so it can be mailed or archived alone; the Markdown links the files.
"""

from __future__ import annotations

import base64
import html
import math
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.anytime import anytime_runs
from analysis.comparison_tables import (
    comparison_table,
    enumeration_reference,
    final_indicators,
    format_comparison,
)
from analysis.figures import anytime_curves, parallel_coordinates, scatter_matrix
from analysis.indicators import exact_front, indicator_row
from analysis.interactive import HtmlBlock
from analysis.publish import staged
from analysis.tables import ALPHA, flag_fronts, front_shares, paper_table
from grammar_evo.search.results import csv_table

IMAGE_TYPES = {
    ".png": "image/png",
    ".svg": "image/svg+xml",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
}
MAX_ROWS = 200
_CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1.5em}
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}
th{background:#f0f0f0}img{max-width:100%}code{background:#f4f4f4;padding:0 3px}
.note{color:#666;font-size:0.85em}"""


@dataclass(frozen=True)
class Section:
    """A report section: a heading and its items (DataFrame, str text or Path figure)."""

    heading: str
    items: tuple = ()

    @classmethod
    def of(cls, section) -> Section:
        """A Section from a Section or a ``(heading, item or list of items)`` pair.

        Raises
        ------
        TypeError
            If ``section`` is neither, or an item is not a DataFrame, str or Path.
        """
        if isinstance(section, Section):
            heading, items = section.heading, section.items
        elif isinstance(section, tuple) and len(section) == 2:
            heading, content = section
            items = tuple(content) if isinstance(content, list | tuple) else (content,)
        else:
            raise TypeError(
                f"a section must be a Section or a (heading, content) pair, got "
                f"{type(section).__name__}"
            )
        for item in items:
            if not isinstance(item, pd.DataFrame | str | Path | HtmlBlock):
                raise TypeError(
                    f"section {heading!r}: an item must be a DataFrame, str, "
                    f"Path or HtmlBlock, got {type(item).__name__}"
                )
        return cls(str(heading), tuple(items))


@dataclass(frozen=True)
class ReportFiles:
    """The files of a written report."""

    markdown: Path
    html: Path
    tables: tuple[Path, ...]

    @property
    def paths(self) -> list[Path]:
        return [self.markdown, self.html, *self.tables]


def slug(text: str) -> str:
    """A file-name-safe form of a heading."""
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_") or "table"


def _has_index(df: pd.DataFrame) -> bool:
    return not (
        isinstance(df.index, pd.RangeIndex)
        and df.index.name is None
        and df.index.start == 0
        and df.index.step == 1
    )


def _cell(value, digits: int) -> str:
    if isinstance(value, float | np.floating):
        return "" if math.isnan(value) else f"{value:.{digits}g}"
    return "" if value is None else str(value)


def markdown_table(df: pd.DataFrame, digits: int = 4) -> str:
    """A DataFrame as a GitHub Markdown table (the index too when it is not the default),
    floats to ``digits`` significant digits, NaN blank, "|" escaped."""
    shown = df.reset_index() if _has_index(df) else df

    def esc(v) -> str:
        return _cell(v, digits).replace("|", "\\|").replace("\n", " ")

    lines = [
        "| " + " | ".join(esc(c) for c in shown.columns) + " |",
        "|" + "---|" * len(shown.columns),
    ]
    lines += [
        "| " + " | ".join(esc(v) for v in row) + " |" for row in shown.itertuples(index=False)
    ]
    return "\n".join(lines)


def html_table(df: pd.DataFrame, digits: int = 4) -> str:
    """A DataFrame as an HTML table, like :func:`markdown_table`."""
    shown = df.reset_index() if _has_index(df) else df
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in shown.columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_cell(v, digits))}</td>" for v in row) + "</tr>\n"
        for row in shown.itertuples(index=False)
    )
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}</tbody>\n</table>"


def _inline(text: str) -> str:
    parts = text.split("`")
    return "".join(
        f"<code>{html.escape(p)}</code>" if k % 2 else html.escape(p) for k, p in enumerate(parts)
    )


def text_html(text: str) -> str:
    """Markdown-ish text as HTML: blank-line paragraphs, "- " list items, `code`."""
    out = []
    for block in re.split(r"\n\s*\n", text.strip()):
        lines = block.splitlines()
        if lines and all(line.lstrip().startswith("- ") for line in lines):
            items = "".join(f"<li>{_inline(line.lstrip()[2:])}</li>" for line in lines)
            out.append(f"<ul>{items}</ul>")
        elif lines:
            out.append(f"<p>{_inline(' '.join(lines))}</p>")
    return "\n".join(out)


def _figure_groups(paths: Sequence[Path]) -> list[list[Path]]:
    """Consecutive files of one stem (e.g. x.png, x.svg) as one figure."""
    groups: list[list[Path]] = []
    for p in paths:
        if groups and groups[-1][0].with_suffix("") == p.with_suffix(""):
            groups[-1].append(p)
        else:
            groups.append([p])
    return groups


def _embed(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (
        f'<img alt="{html.escape(path.stem)}" '
        f'src="data:{IMAGE_TYPES[path.suffix.lower()]};base64,{data}">'
    )


def _figure(group: list[Path], out_dir: Path) -> tuple[str, str]:
    for p in group:
        if not p.is_file() or p.stat().st_size == 0:
            raise FileNotFoundError(f"figure file {p} is missing or empty")
    images = [p for p in group if p.suffix.lower() in IMAGE_TYPES]
    rel = {p: Path(os.path.relpath(p.resolve(), out_dir.resolve())).as_posix() for p in group}
    # the raster shows inline; the other files (an SVG beside a PNG, or any file) are links
    shown = next((p for p in images if p.suffix.lower() != ".svg"), images[0] if images else None)
    others = [p for p in group if p != shown]
    if shown is None:  # files that are no image: plain links
        md = [", ".join(f"[{p.name}]({rel[p]})" for p in group)]
    else:
        md = [f"![{group[0].stem}]({rel[shown]})"]
        if others:
            md.append("(" + ", ".join(f"[{p.suffix[1:].upper()}]({rel[p]})" for p in others) + ")")
    links = ", ".join(f'<a href="{html.escape(rel[p])}">{html.escape(p.name)}</a>' for p in others)
    body = (_embed(shown) if shown else "") + (f'<p class="note">{links}</p>' if links else "")
    return " ".join(md), f"<figure>{body}</figure>"


def _runs_of_paths(items) -> list:
    """The items with each run of consecutive paths gathered into one list."""
    out: list = []
    for item in items:
        if isinstance(item, Path) and out and isinstance(out[-1], list):
            out[-1].append(item)
        else:
            out.append([item] if isinstance(item, Path) else item)
    return out


def _free_name(out: Path, stem: str, taken: list[Path]) -> Path:
    """``stem.csv`` in ``out``, or ``stem_2.csv``, ``stem_3.csv``... if already taken."""
    path, n = out / f"{stem}.csv", 2
    while path in taken:
        path, n = out / f"{stem}_{n}.csv", n + 1
    return path


def write_document(
    out_dir: str | Path,
    title: str,
    sections: Iterable,
    name: str = "report",
    max_rows: int = MAX_ROWS,
) -> ReportFiles:
    """Write ``<name>.md``, ``<name>.html`` and every DataFrame as a CSV into ``out_dir``,
    never over a file that no report wrote there (see :mod:`analysis.publish`).

    Parameters
    ----------
    out_dir : path
    title : str
    sections : iterable
        :class:`Section` values or ``(heading, content)`` pairs, content one item or a list:
        a DataFrame (its index is written when it is not the default one), a str of text,
        a Path of a figure (PNG, SVG, JPEG) or of any file (linked).
    name : str
        Stem of the Markdown and HTML files.
    max_rows : int
        Rows of a table shown in the Markdown and HTML (the CSV has them all).

    Returns
    -------
    ReportFiles

    Raises
    ------
    TypeError
        If a section or item has the wrong type.
    FileNotFoundError
        If a figure file is missing or empty.
    ConfigError
        If one of the files to write exists and no report wrote it; then none is written.
    """
    out = Path(out_dir)
    with staged(out) as tmp:
        return _write_document(out, tmp, title, sections, name, max_rows)


def _write_document(
    out: Path, tmp: Path, title: str, sections: Iterable, name: str, max_rows: int
) -> ReportFiles:
    """:func:`write_document` with the files written into ``tmp``, named as in ``out``."""
    md = [f"# {title}", ""]
    body = [f"<h1>{html.escape(title)}</h1>"]
    tables: list[Path] = []
    for section in map(Section.of, sections):
        md += [f"## {section.heading}", ""]
        body.append(f"<h2>{html.escape(section.heading)}</h2>")
        for item in _runs_of_paths(section.items):
            if isinstance(item, list):
                for group in _figure_groups(item):
                    text, tag = _figure(group, out)
                    md += [text, ""]
                    body.append(tag)
            elif isinstance(item, pd.DataFrame):
                csv = _free_name(out, slug(section.heading), tables)
                # genomes as text cells: a reader would take 001011 for the number 1011
                csv_table(item).to_csv(tmp / csv.name, index=_has_index(item))
                tables.append(csv)
                shown = item.head(max_rows)
                note = (
                    f"{len(shown)} of {len(item)} rows shown; " if len(item) > max_rows else ""
                ) + f"CSV: `{csv.name}`"
                md += [markdown_table(shown), "", f"*{note}*", ""]
                body += [html_table(shown), f'<p class="note">{_inline(note)}</p>']
            elif isinstance(item, HtmlBlock):  # the page's own markup, e.g. the explorer
                md += [item.markdown, ""]
                body.append(item.html)
            else:
                md += [item.strip(), ""]
                body.append(text_html(item))
    md_path = out / f"{name}.md"
    (tmp / md_path.name).write_text("\n".join(md))
    html_path = out / f"{name}.html"
    (tmp / html_path.name).write_text(
        f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )
    return ReportFiles(md_path, html_path, tuple(tables))


def _summary_frame(summary: dict) -> pd.DataFrame:
    return pd.DataFrame({"item": list(summary), "value": [str(v) for v in summary.values()]})


def run_sections(
    designs: pd.DataFrame,
    objectives: Sequence[str],
    out_dir: str | Path,
    summary: dict | None = None,
    exact: tuple | None = None,
    alpha: float = ALPHA,
    units: dict | None = None,
) -> list[Section]:
    """Sections of a one-run report: the summary (``summary`` items, then the front counts),
    the paper-style design table (metrics normalised by the maximum, min / max / avg /
    st. dev. rows, Pareto and α-Pareto flags), the scatter matrix and parallel coordinates
    (written into ``out_dir``) and, given ``exact = (keys, F)`` of the exact front, the
    run's indicators against it. The figures' axes carry ``units`` (objective → unit).

    ``designs`` needs ``key``, ``design``, ``valid`` and the objective columns.
    """
    out = Path(out_dir)
    flagged = flag_fronts(designs, objectives, alpha)
    counts = {**(summary or {}), **front_shares(flagged)}
    valid = flagged[flagged["valid"]]
    exact_keys = None if exact is None else exact[0]
    figures = [
        *scatter_matrix(
            flagged, objectives, exact_keys, valid["key"], out / "objectives", units=units
        ),
        *parallel_coordinates(flagged, objectives, out / "pareto_designs", units=units),
    ]
    sections = [
        Section("Run summary", (_summary_frame(counts),)),
        Section(
            f"Designs: metrics normalised by the maximum, Pareto and {alpha}-Pareto flags",
            (paper_table(flagged, objectives).rename_axis("design"),),
        ),
        Section("Objectives and fronts", tuple(figures)),
    ]
    if exact is not None:
        row = indicator_row(
            valid["key"].tolist(), valid[list(objectives)].to_numpy(float), exact[0], exact[1]
        )
        sections.append(
            Section(
                "Indicators against the exact front",
                (
                    "Normalised by the exact front's ideal and nadir; hypervolume reference point "
                    "1.1 in every normalised objective.",
                    pd.DataFrame([row]),
                ),
            )
        )
    return sections


def comparison_sections(
    enumeration: pd.DataFrame,
    runs: dict,
    objectives: Sequence[str],
    out_dir: str | Path,
    budget: int | None = None,
    alpha: float = ALPHA,
    units: dict | None = None,
) -> list[Section]:
    """Sections of a comparison report: the comparison table over seeds (median and
    quartiles, the enumeration as reference), every run's final indicators, the anytime
    curves (figure and ``anytime.csv``), per method the scatter matrix of the exact front
    and of the front of everything its seeds found, and the enumeration's design table.

    Parameters
    ----------
    enumeration : DataFrame
        The exhaustive enumeration's design table (``key``, ``design``, ``valid``,
        objectives), which defines the exact front.
    runs : dict
        (method, seed) → the run's design table with ``eval_order`` (see
        :mod:`analysis.anytime`).
    budget : int, optional
        Cut every run at this many unique evaluations for the final indicators (the
        anytime curves show every budget).

    Raises
    ------
    ValueError
        If there are no runs or the enumeration has no valid design.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keys, F = exact_front(enumeration, objectives)
    finals = final_indicators(runs, objectives, keys, F, budget=budget)
    table = comparison_table(finals, enumeration_reference(enumeration))
    curves = anytime_runs(runs, objectives, keys, F)
    curves_csv = out / "anytime.csv"
    curves.to_csv(curves_csv, index=False)
    methods = list(dict.fromkeys(m for m, _ in runs))
    seeds = sorted({s for _, s in runs})
    setup = (
        f"- exact front: {len(keys)} Pareto designs of {int(enumeration['valid'].sum())} "
        f"valid ({len(enumeration)} unique designs)\n"
        f"- methods: {', '.join(map(str, methods))}; seeds: {len(seeds)}; final "
        "indicators "
        + ("at the end of each run" if budget is None else f"after {budget} unique evaluations")
        + "\n"
        "- indicators normalised by the exact front's ideal and nadir; hypervolume "
        "reference point 1.1 in every normalised objective; `evals_to_recall`: unique "
        "evaluations until every exact Pareto design was found (inf: never)"
    )
    found = {
        method: pd.concat(
            [t.loc[t["valid"].astype(bool), "key"] for (m, _), t in runs.items() if m == method]
        )
        for method in methods
    }
    fronts = scatter_matrix(enumeration, objectives, keys, found, out / "fronts", units=units)
    flagged = flag_fronts(enumeration, objectives, alpha)
    return [
        Section("Setup", (setup,)),
        Section("Comparison over seeds: median [q25, q75]", (format_comparison(table),)),
        Section("Comparison over seeds (numbers)", (table,)),
        Section("Final indicators of every run", (finals,)),
        Section(
            "Anytime indicators",
            (*anytime_curves(curves, out / "anytime", enumeration=len(enumeration)), curves_csv),
        ),
        Section("Exact front and the front found by each method over all its seeds", tuple(fronts)),
        Section(
            f"Exhaustive enumeration: metrics normalised by the maximum, Pareto and "
            f"{alpha}-Pareto flags",
            (
                paper_table(flagged, objectives).rename_axis("design"),
                *parallel_coordinates(flagged, objectives, out / "exact_pareto", units=units),
            ),
        ),
    ]
