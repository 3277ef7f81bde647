"""A search over gridshell supermesh constructions: sequences of symmetric strip additions
read on the current mesh, counted by the design space they give.

Each *move* computes its polyedges on the mesh it is applied to (so any order of moves is
meaningful) and adds them as one symmetric set: a single closed ring, a mirrored pair or four
strips, one per quadrant. Moves are named by what they stand for in section 3.1:

The moves are those of :mod:`analysis.studies.gridshell_moves`.

After every move the mesh is redrawn on the ellipse (Tutte's embedding). A sequence is kept
when its supermesh has ten strips in six groups under the two mirrors; its 64 genomes are
then decoded and counted: invalid genomes, designs by isomorphism alone, and designs by
isomorphism after density reduction (the shipped rule). Evaluating the best sequences is left
to :mod:`analysis.studies.gridshell_constructions` once they are written as rules in
:mod:`problems.gridshell_variants`.

``python -m analysis.studies.gridshell_move_search pairs|arcs|mixed|rings|ring_sweep
[--permute-top K]`` writes a TSV into ``analysis/studies/figures/`` (a few minutes on one core
for each family; ``rings``, two rings round the centre or along the boundary with a pair and
a quadruple in three orders, about 15; ``ring_sweep`` varies the ring size and the half strips
around the best of ``rings``).
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence
from pathlib import Path

from analysis.studies.gridshell_moves import (
    ARCS,
    CURVE,
    MOVES,
    PAIRS,
    QUADS,
    QUADS_MORE,
    RINGS,
    SINGLES,
    Move,
    cols,
    half_cols,
    half_rows,
    inner_ring,
    outer_ring,
    rows,
)
from grammar_evo.design.density_options import decode_raw
from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.space import DesignSpace, decode
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.tracking import add_strips
from grammar_evo.mesh.embedding import embed_on_curve
from grammar_evo.mesh.quadmesh import QuadMesh
from problems.gridshell import initial_quad

FIGURES = Path(__file__).resolve().parent / "figures"


# ---------------------------------------------------------------- building and counting
def apply_move(mesh: QuadMesh, move: Move) -> QuadMesh:
    """Add the move's strips and redraw on the ellipse.

    Raises
    ------
    ValueError
        If the move has no meaning on ``mesh`` or an addition is skipped.
    """
    polyedges = move.polyedges(mesh)
    if not polyedges or any(p is None or len(p) < 2 for p in polyedges):
        raise ValueError(f"{move.name}: no polyedge on this mesh")
    if len(polyedges) == 1:
        mesh = add_strip(mesh, polyedges[0]).mesh
    else:
        result = add_strips(mesh, polyedges, longest_first=False)
        if result.skipped:
            raise ValueError(f"{move.name}: additions skipped")
        mesh = result.mesh
    return embed_on_curve(mesh, CURVE)


def build(moves: Sequence[Move]) -> QuadMesh:
    mesh = initial_quad()
    for move in moves:
        mesh = apply_move(mesh, move)
    return mesh


def space_of(mesh: QuadMesh) -> DesignSpace:
    return DesignSpace(mesh, strip_groups(mesh, [mirror("x"), mirror("y")], tolerance=0.05))


def counts(moves: Sequence[Move]) -> dict | None:
    """The sequence's supermesh counts, or None when it is not ten strips in six groups (or a
    move fails)."""
    try:
        space = space_of(build(moves))
    except Exception:  # noqa: BLE001 — a move that cannot be read on a mesh drops the sequence
        return None
    sizes = sorted(len(g) for g in space.groups)
    if space.supermesh.n_strips != 10 or len(sizes) != 6:
        return None
    raw, reduced, invalid = set(), set(), 0
    for i in range(2**space.n_genes):
        r = decode_raw(space, i)
        if r.mesh is None:
            invalid += 1
            continue
        raw.add(r.key)
        reduced.add(decode(space, i).key)
    return {
        "moves": " ".join(m.name for m in moves),
        "groups": "+".join(map(str, sizes)),
        "invalid": invalid,
        "isomorphism": len(raw),
        "full": len(reduced),
    }


def sequences(family: str):
    """Move sequences of a family, in a fixed order (grid, bands, rings; or pair first)."""
    if family == "pairs":
        yield from (list(c) for c in itertools.combinations(PAIRS, 4))
    elif family == "arcs":
        yield from (list(c) for c in itertools.combinations(PAIRS + ARCS, 4) if set(c) & set(ARCS))
    elif family == "mixed":
        for a, b in itertools.permutations(SINGLES, 2):
            for p in PAIRS:
                for q in QUADS:
                    yield [p, a, b, q]
                    yield [a, p, b, q]
    elif family == "rings":
        for a, b in itertools.combinations(RINGS, 2):
            for p in PAIRS + ARCS:
                for q in QUADS_MORE:
                    yield [p, a, b, q]
                    yield [a, p, b, q]
                    yield [a, b, p, q]
    elif family == "ring_sweep":
        # around the 26-design supermeshes of "rings": ring size, half strips' start and end
        for r, c, r2 in itertools.product(
            (0.6, 0.65, 0.7, 0.75, 0.8), (0.25, 0.35, 0.45), (0.2, 0.3, 0.4)
        ):
            yield [cols(0.35), outer_ring(), inner_ring(r), half_cols(c, r2)]
            yield [outer_ring(), cols(0.35), inner_ring(r), half_rows(c - 0.05, r2)]
            yield [outer_ring(), rows(0.35), inner_ring(r), half_cols(c, r2)]
    else:
        raise ValueError(f"family must be pairs, arcs, mixed, rings or ring_sweep, got {family!r}")


def main(argv=None) -> int:
    import pandas as pd

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("family", choices=("pairs", "arcs", "mixed", "rings", "ring_sweep"))
    parser.add_argument(
        "--permute-top", type=int, default=0, help="also try every order of the K best sequences"
    )
    parser.add_argument(
        "--evaluate",
        type=int,
        metavar="MIN",
        default=None,
        help="evaluate each distinct supermesh with at least MIN designs "
        "(gridshell evaluator, shipped settings) and print its fronts",
    )
    args = parser.parse_args(argv)
    rows_ = [c for c in map(counts, sequences(args.family)) if c]
    if args.permute_top:
        best = sorted(rows_, key=lambda r: -r["full"])[: args.permute_top]
        for r in best:
            names = r["moves"].split()
            for order in itertools.permutations(names):
                if list(order) != names and (c := counts([MOVES[n] for n in order])):
                    rows_.append(c)
    table = pd.DataFrame(rows_).sort_values("full", ascending=False)
    out = FIGURES / f"gridshell_move_search_{args.family}.tsv"
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, sep="\t", index=False)
    print(table.head(20).to_string(index=False))
    print(f"{len(table)} sequences with ten strips in six groups -> {out}")
    if args.evaluate is not None:
        print(evaluate_best(table, args.evaluate).to_string(index=False))
    return 0


def evaluate_best(table, least: int):
    """Pareto and 0.95-Pareto counts of each distinct supermesh of ``table`` with at least
    ``least`` designs (the first sequence reaching it names it)."""
    import pandas as pd

    from analysis.studies.gridshell_constructions import count_rules
    from grammar_evo.design.problem import DesignProblem
    from grammar_evo.evaluators import GridshellConfig, GridshellEvaluator
    from grammar_evo.mesh.isomorphism import canonical_key

    evaluator = GridshellEvaluator(GridshellConfig())
    seen, rows_ = set(), []
    for moves in table.loc[table["full"] >= least, "moves"]:
        mesh = build([MOVES[n] for n in moves.split()])
        key = canonical_key(mesh)
        if key in seen:
            continue
        seen.add(key)
        c = count_rules(
            DesignProblem("gridshell", space_of(mesh), evaluator, ("LP", "C", "D", "S"))
        )
        rows_.append(
            {
                "moves": moves,
                "designs": c["full_designs"],
                "eval_invalid": c["full_eval_invalid"],
                "pareto": c["full_pareto"],
                "alpha_pareto": c["full_alpha"],
            }
        )
    return pd.DataFrame(rows_)


if __name__ == "__main__":
    raise SystemExit(main())
