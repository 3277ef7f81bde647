"""Benchmark of genome decoding: decode and key against the targets of #17.4.

For both scalable families (the pillow one, ``scale``, and ``scale_gridshell``) at g = 12, 16
and 32 and for the registered gridshell and pillow problems, draws random genomes (seeded),
decodes each (strip deletion, topology checks, density reduction, topology and design keys)
and prints the median decode time over all genomes and over the valid ones; at g = 16 and 32
with the ratio to the targets (0.3 ms and 1 ms, ≤ 1 meets them). Over the valid genomes it
splits the decode into its three phases, each timed on its own (the strip deletion with its
checks, the density reduction, the two keys with the anchors) and prints their medians, so
that what a target waits on is plain. It also prints the median
evaluation time (``problem.evaluator.evaluate(design.mesh)``) over a few valid designs and the
share of decoding in it. Times are CPU seconds of this process (other load on the shared
machine matters less than to wall time), the least of a few calls per genome or design. BLAS
runs on one thread, as in a search worker.

Run: ``python -m analysis.benchmarks.bench_decode [--genomes 60] [--designs 2] [--repeats 3]
[--seed 0]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from analysis.benchmarks.common import report, tune_process
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import DesignSpace, decode, delete_cleared
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.isomorphism import design_keys

TARGETS = {16: 0.3e-3, 32: 1e-3}
"""Median decode-and-key seconds of a random genome by number of genes (#17.4)."""
PROBLEMS = (
    ("scale", {"g": 12}),
    ("scale", {"g": 16}),
    ("scale", {"g": 32}),
    ("scale_gridshell", {"g": 12}),
    ("scale_gridshell", {"g": 16}),
    ("scale_gridshell", {"g": 32}),
    ("gridshell", {}),
    ("pillow", {}),
)


def _best_seconds(fn, repeats: int) -> tuple[float, object]:
    """The least CPU time of ``repeats`` calls of ``fn`` (robust to other load on the
    machine) and the value of the last call."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def phase_seconds(space: DesignSpace, genome, repeats: int) -> tuple[float, float, float]:
    """The least CPU seconds, over ``repeats`` fresh decodings of a valid ``genome``, of its
    strip deletion, its density reduction and its keys (as :func:`decode` makes them: each
    decoding deletes afresh, so no phase reuses another decoding's meshes)."""
    best = [float("inf")] * 3
    reduce = space.reduce or reduce_density
    for _ in range(repeats):
        t0 = time.process_time()
        mesh, _ = delete_cleared(space, genome)
        t1 = time.process_time()
        reduced = reduce(mesh)
        t2 = time.process_time()
        design_keys(reduced, None if space.anchors is None else space.anchors(reduced))
        t3 = time.process_time()
        best = [min(b, t) for b, t in zip(best, (t1 - t0, t2 - t1, t3 - t2), strict=True)]
    return best[0], best[1], best[2]


def bench_problem(
    problem: DesignProblem, n_genomes: int, n_designs: int, repeats: int, rng: np.random.Generator
) -> list[str]:
    """Report lines for one problem: decode medians, evaluation median and decode share."""
    space = problem.space
    genomes = [tuple(bool(b) for b in rng.integers(0, 2, space.n_genes)) for _ in range(n_genomes)]
    decode(space, genomes[0])  # warm-up (imports, supermesh caches)
    all_times, valid_times, valid = [], [], []
    for genome in genomes:
        seconds, design = _best_seconds(lambda g=genome: decode(space, g), repeats)
        all_times.append(seconds)
        if design.valid:
            valid_times.append(seconds)
            valid.append(design)
    lines = [
        f"{problem.name}: {space.supermesh}, {space.supermesh.n_strips} strips, "
        f"{space.n_genes} genes, {len(valid)}/{n_genomes} random genomes valid"
    ]
    target = TARGETS.get(space.n_genes)
    lines.append(report("  decode + key, all genomes", statistics.median(all_times), target))
    if not valid:
        lines.append("  no valid design drawn: no evaluation to compare with")
        return lines
    decode_valid = statistics.median(valid_times)
    lines.append(report("  decode + key, valid genomes", decode_valid))
    phases = np.array([phase_seconds(space, design.genome, repeats) for design in valid])
    for name, column in zip(("deletion", "density reduction", "keys"), phases.T, strict=True):
        lines.append(report(f"    phase: {name}", statistics.median(column)))
    if not n_designs:
        return lines
    evaluations = []
    for design in valid[:n_designs]:
        problem.evaluator.evaluate(design.mesh)  # warm-up
        evaluations.append(
            _best_seconds(lambda d=design: problem.evaluator.evaluate(d.mesh), repeats)[0]
        )
    evaluation = statistics.median(evaluations)
    lines.append(report(f"  evaluation, {len(evaluations)} valid designs", evaluation))
    lines.append(f"  {'decode share of an evaluation':<46s} {decode_valid / evaluation:9.1%}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--genomes", type=int, default=60, help="random genomes per problem")
    parser.add_argument("--designs", type=int, default=2, help="valid designs evaluated (0: none)")
    parser.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="calls per genome and per design, the least time kept",
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    tune_process()  # as in a search worker
    rng = np.random.default_rng(args.seed)
    for name, params in PROBLEMS:
        lines = bench_problem(
            get_problem(name, **params), args.genomes, args.designs, args.repeats, rng
        )
        print("\n".join(lines), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
