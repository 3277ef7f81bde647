"""What a problem's design space holds: genes, groups, strips, size, an estimate of its valid
and unique designs by sampling genomes, and a drawing of the supermesh with its groups."""

from __future__ import annotations

import re
from dataclasses import dataclass
from html import escape

import numpy as np

from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import decode, genome_index
from grammar_evo.mesh.quadmesh import QuadMesh

ENUMERABLE_GENES = 16
"""Up to 2^16 genomes the space is enumerated outright (``grammar-evo enumerate``) in minutes:
decoding takes about a millisecond a genome, evaluating each unique design a second or less."""

PALETTE = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)


@dataclass(frozen=True)
class SpaceSummary:
    """The size of a design space and what sampling its genomes found.

    Attributes
    ----------
    n_genes, n_strips, n_genomes : int
    sampled : int
        Genomes decoded (every genome when ``exhaustive``).
    valid : int
        Of those, the ones that decode to a valid design.
    unique : int
        Distinct designs (canonical keys) among the valid ones.
    exhaustive : bool
    reasons : dict
        Invalid genomes by reason, numbers (faces, edges, vertices) replaced by N.
    """

    n_genes: int
    n_strips: int
    n_genomes: int
    sampled: int
    valid: int
    unique: int
    exhaustive: bool
    reasons: dict

    @property
    def valid_fraction(self) -> float:
        return self.valid / self.sampled if self.sampled else 0.0


def summarise(problem: DesignProblem, samples: int = 200, seed: int = 1) -> SpaceSummary:
    """Decode ``samples`` random genomes of ``problem`` (every genome when there are no more
    than that) and count the valid and the unique designs.

    Examples
    --------
    >>> s = summarise(ge.get_problem("toy"), samples=2000)
    >>> s.n_genes, s.exhaustive, s.unique  # the toy space holds 4 designs
    (10, True, 4)
    """
    space = problem.space
    n = space.n_genes
    total = 2**n
    if total <= samples:
        genomes = [tuple(bool(i >> k & 1) for k in range(n)) for i in range(total)]
    else:
        rng = np.random.default_rng(seed)
        seen: dict[int, tuple[bool, ...]] = {}
        while len(seen) < samples:
            g = tuple(bool(b) for b in rng.integers(0, 2, n))
            seen.setdefault(genome_index(g), g)
        genomes = list(seen.values())
    keys, reasons, valid = set(), {}, 0
    for g in genomes:
        design = decode(space, g)
        if design.valid:
            valid += 1
            keys.add(design.key)
        else:
            # "edge (3, 4) is shared by faces (0, 2, 4)" and the like, counted as one kind
            kind = re.sub(r"\([\d, ]+\)|\d+", "N", design.reason)
            reasons[kind] = reasons.get(kind, 0) + 1
    return SpaceSummary(
        n,
        space.supermesh.n_strips,
        total,
        len(genomes),
        valid,
        len(keys),
        total <= samples,
        reasons,
    )


def describe(problem: DesignProblem, summary: SpaceSummary) -> list[str]:
    """The lines ``grammar-evo problem`` prints."""
    space = problem.space
    mesh = space.supermesh
    lines = [
        f"problem {problem.name}: objectives {', '.join(problem.objectives)}",
        f"  supermesh: {mesh.n_vertices} vertices, {mesh.n_faces} faces, "
        f"{mesh.n_strips} strips, {mesh.n_boundaries} boundaries, "
        f"{len(mesh.singularities)} singular vertices",
        f"  genes: {space.n_genes} strip groups, {summary.n_genomes:,} genomes",
    ]
    for i, group in enumerate(space.groups):
        lines.append(f"    gene {i}: strips {', '.join(map(str, group))}")
    for key, value in problem.info.items():
        if key != "groups":
            lines.append(f"  {key}: {value}")
    share = f"{summary.valid} of {summary.sampled}"
    if summary.exhaustive:
        lines.append(f"  every genome decoded: {share} valid, {summary.unique} unique designs")
    else:
        estimate = summary.valid_fraction * summary.n_genomes
        lines.append(
            f"  {summary.sampled} random genomes decoded: {share} valid "
            f"({100 * summary.valid_fraction:.0f} %, about {estimate:,.0f} valid "
            f"genomes in the space), {summary.unique} unique designs among them"
        )
    for reason, count in sorted(summary.reasons.items(), key=lambda r: -r[1]):
        lines.append(f"    {count:6d} invalid: {reason}")
    if space.n_genes <= ENUMERABLE_GENES:
        lines.append(
            f"  the space is small enough to enumerate outright ({summary.n_genomes:,} "
            "genomes): grammar-evo enumerate CONFIG gives the exact Pareto front"
        )
    else:
        lines.append(
            f"  the space is too large to enumerate ({space.n_genes} genes > "
            f"{ENUMERABLE_GENES}): search it with grammar-evo run CONFIG"
        )
    return lines


def supermesh_svg(mesh: QuadMesh, groups, size: float = 640.0) -> str:
    """An SVG drawing of ``mesh`` in plan: faces grey, each strip drawn through the midpoints
    of its rungs in the colour of its group, with the group's number at its middle."""
    xy = mesh.vertices[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    scale = (size - 40) / max(float((hi - lo).max()), 1e-12)

    def at(p: np.ndarray) -> tuple[float, float]:
        return 20 + (p[0] - lo[0]) * scale, size - 20 - (p[1] - lo[1]) * scale

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{size:.0f}" '
        f'height="{size:.0f}" viewBox="0 0 {size:.0f} {size:.0f}">',
        '<rect width="100%" height="100%" fill="white"/>',
    ]
    for cycle in mesh.cycles:
        points = " ".join("{:.1f},{:.1f}".format(*at(xy[v])) for v in cycle)
        parts.append(
            f'<polygon points="{points}" fill="#eeeeee" stroke="#999999" stroke-width="1"/>'
        )
    gene_of = {s: i for i, g in enumerate(groups) for s in g}
    for s, strip in enumerate(mesh.strips):
        mids = [0.5 * (xy[a] + xy[b]) for a, b in strip.rungs]
        if strip.closed:
            mids.append(mids[0])
        colour = PALETTE[gene_of[s] % len(PALETTE)]
        points = " ".join("{:.1f},{:.1f}".format(*at(p)) for p in mids)
        parts.append(
            f'<polyline points="{points}" fill="none" stroke="{colour}" '
            f'stroke-width="3"><title>strip {s}, gene {gene_of[s]}</title></polyline>'
        )
        x, y = at(mids[len(mids) // 2])
        parts.append(
            f'<text x="{x:.1f}" y="{y:.1f}" font-size="12" fill="{colour}" '
            f'font-family="sans-serif">{escape(str(gene_of[s]))}</text>'
        )
    parts.append("</svg>")
    return "\n".join(parts) + "\n"
