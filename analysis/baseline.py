"""The exhaustive baseline of a problem as tables and figures (the paper's Tables 2–3, Figs.
17–18 and 23–24).

:func:`enumerate_problem` is pure apart from the executor: it decodes every genome, evaluates
each unique design once and returns a :class:`Baseline`; :func:`write_baseline`
writes its tables (CSV, Markdown) and gallery figure.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from analysis.gallery import GalleryItem, design_gallery
from analysis.tables import ALPHA, flag_fronts, front_shares, paper_table
from grammar_evo.design.identity import design_id
from grammar_evo.design.problem import DesignProblem
from grammar_evo.search.decoding import decode_all, evaluate_designs
from grammar_evo.search.executors import Executor

PAPER_COUNTS = {
    "gridshell": {
        "genomes": 64,
        "designs": 26,
        "pareto": 5,
        "pareto_share": 0.19,
        "alpha_pareto": 14,
        "alpha_pareto_share": 0.54,
    },
    "pillow": {"genomes": 32, "designs": 14, "pareto": 8, "pareto_share": 0.57},
}


@dataclass(frozen=True)
class Baseline:
    """Every design of a problem's space, evaluated in memory (the stored enumeration of a
    config is :class:`grammar_evo.search.enumeration.EnumerationResult`).

    Attributes
    ----------
    problem : DesignProblem
    table : DataFrame
        One row per unique design (evaluation-invalid ones included, flagged).
    invalid_genomes : dict
        Reason → number of genomes that decode to no valid design.
    designs : list
        ``(Design, Evaluation)`` per row of ``table``.
    timings : dict
        Seconds per stage: decode, evaluate, tables.
    """

    problem: DesignProblem
    table: pd.DataFrame
    invalid_genomes: dict[str, int]
    designs: list = field(repr=False)
    timings: dict[str, float]

    @property
    def n_genomes(self) -> int:
        return 2**self.problem.space.n_genes


def enumerate_problem(
    problem: DesignProblem, executor: Executor | None = None, alpha: float = ALPHA
) -> Baseline:
    """Enumerate, deduplicate and evaluate every design of ``problem``."""
    t0 = time.perf_counter()
    found = decode_all(problem.space, executor)
    t1 = time.perf_counter()
    results = evaluate_designs(problem.space, problem.evaluator, found, executor)
    t2 = time.perf_counter()
    rows = []
    for design, evaluation, seconds in results:
        genomes = found.genomes[design.key]
        row = {
            "design": design_id(design.key),
            "key": design.key.hex(),
            "topology": design_id(found.topology[design.key]),
            "genomes": " ".join(map(str, genomes)),
            "n_genomes": len(genomes),
            "first_genome": genomes[0],
            "strips": found.strips[design.key],
            "reduced_strips": design.mesh.n_strips,
            "faces": design.mesh.n_faces,
            "singularities": len(design.mesh.singularities),
            "poles": len(design.mesh.poles),
            "valid": bool(evaluation.valid),
            "reason": evaluation.reason or "",
            "eval_seconds": seconds,
        }
        row.update({m: evaluation.metrics.get(m, float("nan")) for m in problem.objectives})
        rows.append(row)
    table = flag_fronts(pd.DataFrame(rows), problem.objectives, alpha)
    t3 = time.perf_counter()
    return Baseline(
        problem,
        table,
        dict(found.invalid),
        [(d, e) for d, e, _ in results],
        {"decode": t1 - t0, "evaluate": t2 - t1, "tables": t3 - t2},
    )


def counts(result: Baseline) -> dict[str, float]:
    """Our counts: genomes, invalid genomes, unique designs, evaluation-invalid designs, and
    the Pareto and α-Pareto fronts with their shares."""
    table = result.table
    out = {
        "genomes": result.n_genomes,
        "invalid_genomes": sum(result.invalid_genomes.values()),
        "unique_designs": len(table),
        "unique_topologies": int(table["topology"].nunique()),
        "evaluation_invalid": int((~table["valid"]).sum()),
    }
    out.update(front_shares(table))
    return out


def comparison_with_paper(result: Baseline) -> pd.DataFrame:
    """Our counts beside the paper's, for the problem's name."""
    ours = counts(result)
    paper = PAPER_COUNTS.get(result.problem.name, {})
    names = ["genomes", "designs", "pareto", "pareto_share", "alpha_pareto", "alpha_pareto_share"]
    return pd.DataFrame(
        {"ours": [ours[n] for n in names], "paper": [paper.get(n, float("nan")) for n in names]},
        index=names,
    )


def gallery_items(result: Baseline) -> list[GalleryItem]:
    """Gallery entries in table order, with dense meshes where the evaluation kept one."""
    items = []
    metrics = result.problem.objectives
    for (design, evaluation), (_, row) in zip(result.designs, result.table.iterrows(), strict=True):
        items.append(
            GalleryItem(
                title=row["design"],
                coarse=design.mesh,
                metrics={m: row[f"{m}_norm"] for m in metrics},
                dense=evaluation.dense if evaluation.valid else None,
                pareto=bool(row["pareto"]),
            )
        )
    return items


def write_baseline(result: Baseline, out_dir: str | Path) -> list[Path]:
    """Write the design table (CSV), the paper-style table and counts (Markdown) and the
    gallery (PNG, SVG) into ``out_dir``; return the files written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = result.problem.name
    files = []
    csv = out / f"{name}_designs.csv"
    result.table.to_csv(csv, index=False)
    files.append(csv)
    md = out / f"{name}_baseline.md"
    invalid = pd.Series(result.invalid_genomes, name="genomes").rename_axis("reason")
    text = [
        f"# Exhaustive enumeration: {name}",
        "",
        "## Counts beside the paper's",
        comparison_with_paper(result).to_markdown(),
        "",
        "## Genomes that decode to no valid design",
        invalid.to_frame().to_markdown() if len(invalid) else "none",
        "",
        "## Normalised metrics (by the maximum), Pareto and α-Pareto flags",
        paper_table(result.table, result.problem.objectives).to_markdown(),
        "",
        "## Stage timings [s]",
        pd.Series(result.timings).to_frame("seconds").to_markdown(),
    ]
    md.write_text("\n".join(text) + "\n")
    files.append(md)
    files += design_gallery(
        gallery_items(result), result.problem.objectives, out / f"{name}_gallery"
    )
    return files
