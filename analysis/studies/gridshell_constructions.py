"""The gridshell supermesh study: every construction of :mod:`problems.gridshell_variants`
enumerated under three equality rules, with its drawing.

For each construction: the 64 genomes are decoded; invalid genomes are counted; the valid
ones are grouped into designs by

* ``isomorphism`` — isomorphism of the decoded meshes alone (no density rule);
* ``full`` — the default rule: isomorphism after
  :func:`grammar_evo.grammar.density.reduce_density`;
* ``enumerated`` — the narrower rule of :mod:`grammar_evo.design.density_options`: a decoded mesh
  merges only into a coarser decoded mesh it reaches by density-only deletions;

and each design is evaluated once with the gridshell evaluator (the reduced mesh for
``full``, the design's coarsest decoded mesh otherwise), giving its Pareto and 0.95-Pareto
flags among the valid designs. Run ``python -m analysis.studies.gridshell_constructions``
(prints the table and writes the drawings into ``analysis/studies/figures/``); ``--density
NAME`` adds the design-by-design table of one construction.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.studies.drawing import draw_meshes, save_strip_figure
from analysis.tables import ALPHA
from grammar_evo.design.density_options import decode_raw, enumerated_classes
from grammar_evo.design.pareto import alpha_pareto_mask
from grammar_evo.design.space import genome_index
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.isomorphism import canonical_key
from problems.catalog import build_gridshell
from problems.gridshell_variants import CONSTRUCTIONS

FIGURES = Path(__file__).resolve().parent / "figures"
PAPER = {"designs": 26, "pareto": 5, "alpha_pareto": 14}
RULES = ("isomorphism", "full", "enumerated")
EVALUATED_RULES = ("full", "enumerated")


def evaluate(evaluator, mesh):
    """The evaluation of ``mesh``, or None when the evaluator raised (counted apart in the
    tables as ``eval_errors``: an evaluator should report an invalid design, not raise)."""
    try:
        return evaluator.evaluate(mesh)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None


def fronts(evaluations: list, objectives) -> tuple[int, int, int]:
    """Valid designs, Pareto and α-Pareto counts of a list of evaluations."""
    F = np.array([[e.metrics[m] for m in objectives] for e in evaluations if e.valid])
    if not len(F):
        return 0, 0, 0
    return len(F), int(alpha_pareto_mask(F, 1.0).sum()), int(alpha_pareto_mask(F, ALPHA).sum())


def design_classes(space, genomes=None) -> dict:
    """The raw decodings and the designs of each rule: rule → {key: (genomes, mesh)}; over
    every genome of ``space`` or the given genome indices."""
    indices = range(2**space.n_genes) if genomes is None else genomes
    raws = [decode_raw(space, i) for i in indices]
    valid = [r for r in raws if r.mesh is not None]
    iso: dict[bytes, tuple[list[int], object]] = {}
    for r in valid:
        iso.setdefault(r.key, ([], r.mesh))[0].append(genome_index(r.genome))
    full: dict[bytes, tuple[list[int], object]] = {}
    reduced_of = {}
    for key, (_, mesh) in iso.items():
        reduced = reduce_density(mesh)
        reduced_of[key] = canonical_key(reduced)
        full.setdefault(reduced_of[key], ([], reduced))
    for key, (genomes, _) in iso.items():
        full[reduced_of[key]][0].extend(genomes)
    genomes, meshes = enumerated_classes(valid)
    enumerated = {k: (g, meshes[k]) for k, g in genomes.items()}
    invalid = Counter(r.reason for r in raws if r.mesh is None)
    return {
        "raws": raws,
        "invalid": invalid,
        "isomorphism": iso,
        "full": full,
        "enumerated": enumerated,
        "reduced_of": reduced_of,
    }


def study(name: str, reject_concave: bool | None = None) -> dict:
    """Counts of one construction under the three rules, with the registered gridshell's
    evaluator (its ``reject_concave`` unless given)."""
    params = {} if reject_concave is None else {"reject_concave": reject_concave}
    problem = build_gridshell(construction=name, **params)
    row = {"construction": name}
    row.update(count_rules(problem))
    return row


def count_rules(problem, genomes=None) -> dict:
    """Designs, evaluation-invalid designs, Pareto and α-Pareto counts of a problem's space
    (or of the given genomes) under each rule of :data:`RULES`."""
    space = problem.space
    classes = design_classes(space, genomes)
    n_genomes = 2**space.n_genes if genomes is None else len(genomes)
    row = {
        "strips": space.supermesh.n_strips,
        "groups": "+".join(str(len(g)) for g in space.groups),
        "genomes": n_genomes,
        "invalid": sum(classes["invalid"].values()),
    }
    cache: dict[bytes, object] = {}
    row["isomorphism_designs"] = len(classes["isomorphism"])
    # designs are evaluated under the two density rules only: without a density rule the
    # decoded meshes keep the supermesh's collapsed vertices, which no search evaluates
    for rule in EVALUATED_RULES:
        evaluations = []
        for key, (_, mesh) in classes[rule].items():
            if key not in cache:
                cache[key] = evaluate(problem.evaluator, mesh)
            evaluations.append(cache[key])
        n, p, a = fronts([e for e in evaluations if e is not None], problem.objectives)
        row[f"{rule}_designs"] = len(classes[rule])
        row[f"{rule}_eval_errors"] = sum(e is None for e in evaluations)
        row[f"{rule}_eval_invalid"] = len(classes[rule]) - n - row[f"{rule}_eval_errors"]
        row[f"{rule}_pareto"] = p
        row[f"{rule}_alpha"] = a
    row["_classes"] = classes
    row["_problem"] = problem
    return row


def distance_to_paper(row: dict, rule: str = "full") -> float:
    """Sum of relative differences from the paper's 26 / 5 / 14."""
    return (
        abs(row[f"{rule}_designs"] - PAPER["designs"]) / PAPER["designs"]
        + abs(row[f"{rule}_pareto"] - PAPER["pareto"]) / PAPER["pareto"]
        + abs(row[f"{rule}_alpha"] - PAPER["alpha_pareto"]) / PAPER["alpha_pareto"]
    )


def redrawn(mesh):
    """A design mesh redrawn on the ellipse (decoded meshes keep the supermesh's collapsed
    positions)."""
    from grammar_evo.mesh.embedding import embed_on_curve, parametric_ellipse
    from problems.gridshell import SEMI_AXES

    return embed_on_curve(mesh, parametric_ellipse(*SEMI_AXES))


def draw(name: str, row: dict, out: Path = FIGURES) -> list[Path]:
    """The supermesh with its groups, and the designs of the full rule."""
    space = row["_problem"].space
    files = [
        save_strip_figure(
            space.supermesh,
            space.groups,
            out / f"gridshell_{name}.png",
            f"{name}: {space.supermesh.n_strips} strips, groups {row['groups']}",
        )
    ]
    designs = row["_classes"]["full"]
    items = [
        (f"{min(g)}: {len(g)} genomes", redrawn(m))
        for g, m in sorted(designs.values(), key=lambda gm: min(gm[0]))
    ]
    files.append(draw_meshes(items, out / f"gridshell_{name}_designs.png"))
    return files


def density_groups(space, raw) -> str:
    """The density-only strips of a decoded mesh, named by the supermesh group they come
    from (``g2: 2/2`` = both strips of group 2), or ``-``."""
    from grammar_evo.grammar.deletion import delete_strips, surviving_strips
    from grammar_evo.grammar.density import density_strips

    cleared = space.cleared_strips(raw.genome)
    if cleared:
        survivors = surviving_strips(space.supermesh, delete_strips(space.supermesh, cleared))
    else:
        survivors = {s: s for s in range(space.supermesh.n_strips)}
    origin: dict[int, list[int]] = {}
    for old, new in survivors.items():
        origin.setdefault(new, []).append(old)
    group_of = {s: i for i, g in enumerate(space.groups) for s in g}
    hits = Counter()
    for s in density_strips(raw.mesh):
        for old in origin.get(s, []):
            hits[group_of[old]] += 1
    return " ".join(f"g{g}: {k}/{len(space.groups[g])}" for g, k in sorted(hits.items())) or "-"


def density_table(row: dict) -> pd.DataFrame:
    """Design by design for one construction: each genome, its decoded mesh (strips,
    singularities), the isomorphism class and the design of each density rule it falls in
    (named by their smallest genome), and which strips of it are density only, by group."""
    classes = row["_classes"]
    space = row["_problem"].space
    iso_rep = {k: min(g) for k, (g, _) in classes["isomorphism"].items()}
    full_rep = {k: min(g) for k, (g, _) in classes["full"].items()}
    enum_rep = {i: min(g) for g, _ in classes["enumerated"].values() for i in g}
    rows = []
    for r in classes["raws"]:
        i = genome_index(r.genome)
        kept = [j for j, bit in enumerate(r.genome) if bit]
        entry = {"genome": i, "groups kept": " ".join(map(str, kept)) or "-"}
        if r.mesh is None:
            entry.update({"valid": False, "note": r.reason})
        else:
            entry.update(
                {
                    "valid": True,
                    "strips": r.mesh.n_strips,
                    "singular": len(r.mesh.singularities),
                    "iso class": iso_rep[r.key],
                    "density strips": density_groups(space, r),
                    "reduced strips": classes["full"][classes["reduced_of"][r.key]][1].n_strips,
                    "full design": full_rep[classes["reduced_of"][r.key]],
                    "enumerated design": enum_rep[i],
                    "note": "",
                }
            )
        rows.append(entry)
    return pd.DataFrame(rows)


def draw_genomes(name: str, row: dict, out: Path = FIGURES) -> Path:
    """Every valid genome's decoded mesh, titled with the design it merges into."""
    table = density_table(row).set_index("genome")
    items = []
    for r in row["_classes"]["raws"]:
        if r.mesh is None:
            continue
        i = genome_index(r.genome)
        items.append((f"{i} -> {int(table.loc[i, 'full design'])}", redrawn(r.mesh)))
    return draw_meshes(items, out / f"gridshell_{name}_genomes.png", columns=10)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--density", help="print the design-by-design table of a construction")
    parser.add_argument("--no-draw", action="store_true")
    parser.add_argument(
        "--concave",
        choices=("keep", "reject"),
        help="evaluate designs whose relaxed plan has a concave face, or reject "
        "them (default: as the registered gridshell)",
    )
    args = parser.parse_args(argv)
    rows = []
    for name in CONSTRUCTIONS:
        row = study(name, None if args.concave is None else args.concave == "reject")
        if not args.no_draw:
            draw(name, row)
        rows.append(row)
    table = pd.DataFrame([{k: v for k, v in r.items() if not k.startswith("_")} for r in rows])
    table["distance"] = [round(distance_to_paper(r), 2) for r in rows]
    pd.set_option("display.width", 200)
    print(table.to_string(index=False))
    if args.density:
        row = next(r for r in rows if r["construction"] == args.density)
        print(density_table(row).to_string(index=False))
        if not args.no_draw:
            draw_genomes(args.density, row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
