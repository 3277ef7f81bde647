"""Benchmark of the geometry's rejections (#16.6): how many topologically valid designs does
the evaluator reject, and why?

For each problem every genome is decoded; the designs (by design key) that decode to a valid
mesh are evaluated (all of them, or a seeded sample of ``--sample``), and the invalid ones are
counted by reason class (:mod:`grammar_evo.evaluators.reasons`). Target: at most 2 % rejected
on each problem. Besides the paper problems and the scalable members, ``ellipse10`` is the
gridshell's ellipse grown by a ring and a mirror pair of pole-ended strips (10 groups under the
mirror x → −x). Run ``python -m analysis.benchmarks.bench_rejections [--problems
pillow,gridshell,scale8,scale12,ellipse10] [--sample 300] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from functools import cache

import numpy as np

from analysis.benchmarks.common import tune_process
from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import DesignSpace
from grammar_evo.evaluators import GridshellConfig, GridshellEvaluator
from grammar_evo.grammar.rules import AddStrip, AddStrips, apply_rules
from grammar_evo.mesh.embedding import parametric_ellipse
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.executors import ProcessExecutor
from grammar_evo.search.records import RecordTask

TARGET = 0.02


@cache
def ellipse_space() -> DesignSpace:
    """The gridshell's supermesh with a ring along the ellipse and two pole-ended strips from
    the lower corners inwards, grouped under the mirror x → −x (10 genes)."""
    from problems.gridshell import SEMI_AXES, gridshell_supermesh

    a, b = SEMI_AXES
    mesh, _ = gridshell_supermesh()
    ring = AddStrip(
        tuple((sx * a * 0.72, sy * b * 0.72) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))),
        along_boundary=True,
        closed=True,
        label="ring",
    )
    poles = AddStrips(
        (
            AddStrip(((-5.3, -3.5), (-2.0, -1.3)), pole_end=True),
            AddStrip(((5.3, -3.5), (2.0, -1.3)), pole_end=True),
        ),
        label="pole-ended strips",
    )
    grown, _ = apply_rules(mesh, (ring, poles), parametric_ellipse(a, b))
    return DesignSpace(grown, strip_groups(grown, [mirror("y")], tolerance=0.05))


def problem(name: str) -> DesignProblem:
    if name == "ellipse10":
        # concave quads kept, as in the gridshell problem (see build_gridshell)
        evaluator = GridshellEvaluator(GridshellConfig(reject_concave=False))
        return DesignProblem("ellipse10", ellipse_space(), evaluator, ("LP", "C", "D", "S"))
    if name.startswith("scale"):
        return get_problem("scale", g=int(name[5:]))
    return get_problem(name)


def bench(name: str, sample: int | None, executor) -> list[str]:
    prob = problem(name)
    t0 = time.perf_counter()
    found = decode_all(prob.space, executor)
    reps = found.representatives()
    if sample is not None and sample < len(reps):
        pick = np.random.default_rng(0).choice(len(reps), sample, replace=False)
        reps = [reps[i] for i in sorted(pick)]
    # records, as a search makes them: an evaluator's exception is the design's reason
    task = RecordTask(prob.space, prob.evaluator, prob.objectives)
    results = executor.map(task, [i for _, i in reps])
    seconds = time.perf_counter() - t0
    classes = Counter(r.reason_class for r in results if not r.valid)
    rejected = sum(classes.values())
    rate = rejected / max(len(results), 1)
    verdict = "ok" if rate <= TARGET else "MISSED"
    of = "" if len(results) == len(found.genomes) else f" (a sample of {len(results)})"
    lines = [
        f"## {name}: {2**prob.space.n_genes} genomes, {len(found.genomes)} valid "
        f"designs{of}, {found.n_topologies} topologies ({seconds:.0f} s)",
        f"rejected by the geometry: {rejected} of {len(results)} = {100 * rate:.1f} % "
        f"(target {100 * TARGET:.0f} %: {verdict})",
    ]
    lines += [f"  {code}: {n}" for code, n in classes.most_common()]
    return lines + [""]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="pillow,gridshell,scale8,scale12,ellipse10")
    parser.add_argument(
        "--sample",
        type=int,
        default=None,
        help="evaluate at most this many designs per problem (default: all)",
    )
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    tune_process()
    with ProcessExecutor(args.workers) as executor:
        for name in args.problems.split(","):
            print("\n".join(bench(name, args.sample, executor)), flush=True)


if __name__ == "__main__":
    main()
