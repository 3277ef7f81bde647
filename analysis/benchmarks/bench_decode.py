"""Benchmark of genome decoding against evaluation: is the topology core a bottleneck?

For the scale family (g = 8, 20, 32) and the gridshell and pillow problems, draws random
genomes (seeded), decodes each (strip deletion, density reduction, canonical key) and prints
the median decode time over all genomes and over the valid ones, the median evaluation time
(``problem.evaluator.evaluate(design.mesh)``) over a few valid designs, and the share of
decoding in the time of an evaluation, with the ratio to the target share ≤ 20 %. The time of
one genome or design is the least of a few calls, so that other load on the machine matters
less. BLAS runs on one thread, as in a search worker.

Run: ``python -m analysis.benchmarks.bench_decode [--genomes 60] [--designs 4] [--repeats 5]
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
from grammar_evo.design.space import decode

TARGET_SHARE = 0.2
PROBLEMS = (
    ("scale", {"g": 8}),
    ("scale", {"g": 20}),
    ("scale", {"g": 32}),
    ("gridshell", {}),
    ("pillow", {}),
)


def _best_seconds(fn, repeats: int) -> tuple[float, object]:
    """The least wall time of ``repeats`` calls of ``fn`` (robust to other load on the
    machine) and the value of the last call."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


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
    lines.append(report("  decode + key, all genomes", statistics.median(all_times)))
    if not valid:
        lines.append("  no valid design drawn: no evaluation to compare with")
        return lines
    decode_valid = statistics.median(valid_times)
    lines.append(report("  decode + key, valid genomes", decode_valid))
    evaluations = []
    for design in valid[:n_designs]:
        problem.evaluator.evaluate(design.mesh)  # warm-up
        evaluations.append(
            _best_seconds(lambda d=design: problem.evaluator.evaluate(d.mesh), repeats)[0]
        )
    evaluation = statistics.median(evaluations)
    lines.append(report(f"  evaluation, {len(evaluations)} valid designs", evaluation))
    share = decode_valid / evaluation
    verdict = "ok" if share <= TARGET_SHARE else "MISSED"
    lines.append(
        f"  {'decode share of an evaluation':<46s} {share * 100:9.1f} %"
        f"    target {TARGET_SHARE * 100:.0f} %, ratio {share / TARGET_SHARE:5.2f} "
        f"{verdict}"
    )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--genomes", type=int, default=60, help="random genomes per problem")
    parser.add_argument("--designs", type=int, default=4, help="valid designs evaluated")
    parser.add_argument(
        "--repeats",
        type=int,
        default=5,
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
