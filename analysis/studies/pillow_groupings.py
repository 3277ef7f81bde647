"""Which groupings of the pillow supermesh's 17 strips give five symmetric groups?

The pillow problem (square plan, corner supports, central point load) is invariant under the
eight symmetries of the square. The supermesh's strips are: the 2 × 2 grid's four strips, the
ring along the boundary, four radial strips ending at the centre pole and eight strips ending
at the corner poles (two per corner). Orbits under a subgroup of the square's symmetries give
a grouping; this script lists the subgroups' groupings, and two groupings that are not orbits
(the grid kept in every design, as if it were not a gene; the axis mirrors with the grid and
the radial strips each in one group), and enumerates those with five groups under the three
equality rules of :mod:`analysis.studies.gridshell_constructions`, with the pillow evaluator.

``python -m analysis.studies.pillow_groupings`` prints the table and draws each grouping into
``analysis/studies/figures/``.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from analysis.studies.drawing import save_strip_figure
from analysis.studies.gridshell_constructions import FIGURES, count_rules
from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace
from problems.catalog import build_pillow

PAPER = {"genomes": 32, "designs": 14, "pareto": 8}


def rotation(quarter_turns: int) -> np.ndarray:
    m = np.eye(3)
    c, s = np.cos(np.pi / 2 * quarter_turns), np.sin(np.pi / 2 * quarter_turns)
    m[:2, :2] = [[c, -s], [s, c]]
    return m


SLUGS = {
    "D4: axes and diagonals": "d4",
    "D2: mirrors about the axes (shipped)": "d2_axes",
    "D2: mirrors about the diagonals": "d2_diagonals",
    "C4: quarter turns": "c4",
    "C2: half turn": "c2",
    "D2 axes, grid and radial strips each one group": "d2_axes_grid_radial_merged",
    "D2 axes, grid always kept (5 genes)": "d2_axes_grid_kept",
    "by input: submesh, then each input's strips by the axis mirrors": "by_input",
}

SYMMETRIES = {
    "D4: axes and diagonals": (mirror("x"), mirror("y"), mirror((1, 1))),
    "D2: mirrors about the axes (shipped)": (mirror("x"), mirror("y")),
    "D2: mirrors about the diagonals": (mirror((1, 1)), mirror((1, -1))),
    "C4: quarter turns": (rotation(1),),
    "C2: half turn": (rotation(2),),
}


def groupings(mesh) -> dict[str, tuple]:
    """Every candidate grouping by name: (groups, genome indices or None for all)."""
    out = {name: (strip_groups(mesh, t, tolerance=0.05), None) for name, t in SYMMETRIES.items()}
    axes = out["D2: mirrors about the axes (shipped)"][0]
    d4 = out["D4: axes and diagonals"][0]
    grid = next(
        g
        for g in d4
        if len(g) == 4
        and all(len(mesh.strips[s].ends) == 2 and "pole" not in mesh.strips[s].ends for s in g)
    )
    radial = next(g for g in d4 if len(g) == 4 and g != grid)
    others = [g for g in axes if not set(g) & (set(grid) | set(radial))]
    merged = tuple(sorted([grid, radial, *others]))
    out["D2 axes, grid and radial strips each one group"] = (merged, None)
    # the grid as a group that every genome keeps: 2^5 genomes of the axis grouping
    fixed = tuple(sorted([grid, *[g for g in axes if not set(g) & set(grid)]]))
    bit = fixed.index(grid)
    keep = [i for i in range(2 ** len(fixed)) if i >> bit & 1]
    out["D2 axes, grid always kept (5 genes)"] = (fixed, keep)
    # by provenance in the union: the intersection submesh's strips (grid and ring) as one
    # group, each input's own strips split by the axis mirrors (the paper's colours: cyan;
    # blue and pink; green and red)
    from problems.pillow import pillow_union

    result, union_mesh = pillow_union()
    provenance = result.supermeshes[0].provenance
    assert union_mesh.faces == mesh.faces, "the saved pillow supermesh is not the union's"
    submesh = tuple(s for s, p in enumerate(provenance) if p is None)
    split = [tuple(g) for g in axes if not set(g) & set(submesh)]
    out["by input: submesh, then each input's strips by the axis mirrors"] = (
        tuple(sorted([submesh, *split])),
        None,
    )
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-draw", action="store_true")
    args = parser.parse_args(argv)
    base = build_pillow()
    mesh = base.space.supermesh
    rows = []
    for name, (groups, genomes) in groupings(mesh).items():
        n_genes = len(groups) if genomes is None else int(np.log2(len(genomes)))
        row = {"grouping": name, "sizes": "+".join(str(len(g)) for g in groups), "genes": n_genes}
        if n_genes == 5:
            problem = DesignProblem(
                base.name, DesignSpace(mesh, groups), base.evaluator, base.objectives
            )
            counts = count_rules(problem, genomes)
            row.update(
                {
                    k: v
                    for k, v in counts.items()
                    if not k.startswith("_") and k not in ("strips", "groups")
                }
            )
        rows.append(row)
        if not args.no_draw:
            save_strip_figure(
                mesh,
                groups,
                FIGURES / f"pillow_{SLUGS[name]}.png",
                f"pillow, {name}: groups {row['sizes']}",
            )
    pd.set_option("display.width", 250)
    print(pd.DataFrame(rows).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
