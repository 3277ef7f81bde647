"""The interactive part of a report's HTML page: the design explorer.

A scatter plot of two chosen objectives (every point labelled by its design id), the parallel
coordinates of the valid designs, a minimum and a maximum per objective that filter both, and a
panel that shows the design pointed at or clicked: its id, genome, metrics (with units) and its
pictures. The pictures are the report's own embedded images (``<img alt="design_<id>">``, see
:func:`picture_name`), so the page carries each image once.

It is plain JavaScript and inline SVG (``explorer.js`` beside this module), embedded in the
page: the report stays one file that opens offline, with no library to fetch or to pin.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

SCRIPT = Path(__file__).with_name("explorer.js")
STYLE = """.explorer{border:1px solid #ccc;padding:0.6em;margin:1em 0}
.explorer-plots{display:flex;flex-wrap:wrap;gap:1em;align-items:flex-start}
.explorer svg{background:#fff;border:1px solid #eee;font-size:10px}
.explorer .point circle{fill:#aaa;stroke:#555;cursor:pointer}
.explorer .point.pareto circle{fill:#1f77b4}
.explorer .point.picked circle,.explorer .line.picked{stroke:#d62728;stroke-width:3}
.explorer .point text{fill:#333;font-size:9px;pointer-events:none}
.explorer .line{fill:none;stroke:#bbb;stroke-width:1.5;cursor:pointer}
.explorer .line.pareto{stroke:#1f77b4;stroke-width:2}
.explorer .axis-label{font-size:11px}.explorer .tick{fill:#555}
.explorer-panel{margin-top:0.5em;min-height:12em}
.explorer-panel img{max-width:100%}
.explorer-filters label{display:inline-block;margin:0 1.2em 0.3em 0;font-size:0.85em}
.explorer-filters input{width:6.5em}"""


@dataclass(frozen=True)
class HtmlBlock:
    """Raw HTML for a report page and the Markdown that stands for it."""

    html: str
    markdown: str


def picture_name(design: str) -> str:
    """The file stem (and the HTML ``alt``) of a design's pictures."""
    return f"design_{design}"


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def explorer_data(
    designs: pd.DataFrame,
    objectives: Sequence[str],
    units: Mapping[str, str],
    pictured: Sequence[str],
) -> dict:
    """The explorer's data: objectives, units and one entry per design (id, genome,
    validity, Pareto flag, objective values, its picture's name when ``pictured``).

    Raises
    ------
    ValueError
        If ``designs`` lacks a column (``design``, ``genome``, ``valid``, ``pareto``, an
        objective).
    """
    missing = [
        c for c in ("design", "genome", "valid", "pareto", *objectives) if c not in designs.columns
    ]
    if missing:
        raise ValueError(f"the design table lacks the columns {missing}")
    pictured = set(pictured)
    rows = [
        {
            "design": str(row["design"]),
            "genome": str(row["genome"]),
            "valid": bool(row["valid"]),
            "pareto": bool(row["pareto"]) and bool(row["valid"]),
            "metrics": {n: _number(row[n]) for n in objectives},
            "picture": picture_name(row["design"]) if row["design"] in pictured else None,
        }
        for _, row in designs.iterrows()
    ]
    return {
        "objectives": list(objectives),
        "units": {n: str(units[n]) for n in objectives if units.get(n)},
        "designs": rows,
        "unpictured": "Not pictured in this report: `grammar-evo report RUN "
        "--all-designs` pictures every design.",
    }


def explorer(
    designs: pd.DataFrame,
    objectives: Sequence[str],
    units: Mapping[str, str],
    pictured: Sequence[str],
) -> HtmlBlock:
    """Return the design explorer of a design table (see :func:`explorer_data`) as a block
    of HTML (its style, data and script inline) and a Markdown note.

    Raises
    ------
    ValueError
        As :func:`explorer_data`.
    """
    data = json.dumps(explorer_data(designs, objectives, units, pictured))
    # inside <script>, "</" could end the element early
    data = data.replace("</", "<\\/")
    options = '<select class="explorer-x"></select> against <select class="explorer-y"></select>'
    block = f"""<div class="explorer">
<style>{STYLE}</style>
<script type="application/json" class="explorer-data">{data}</script>
<p>Plot {options} &middot; <span class="explorer-count"></span></p>
<div class="explorer-filters"></div>
<div class="explorer-plots">
<svg class="explorer-scatter" viewBox="0 0 480 360" width="480" height="360"
 role="img" aria-label="scatter plot of the designs"></svg>
<svg class="explorer-parallel" role="img" aria-label="parallel coordinates of the designs">
</svg>
</div>
<div class="explorer-panel"></div>
<script>{SCRIPT.read_text()}</script>
</div>"""
    note = (
        "*The HTML report (`report.html`) has the interactive design explorer here: "
        "the designs in a scatter plot and in parallel coordinates, filtered by metric "
        "ranges, each design's pictures and metrics on pointing at it.*"
    )
    return HtmlBlock(block, note)
