"""Benchmark of design identity (#16.1): do genomes sharing a design key get one evaluation?

Every genome (or a seeded sample of them) is decoded and *each genome* is evaluated, not one
representative per key. Genomes are then grouped twice: by topology key (the mesh's
isomorphism class, the paper's equality) and by design key (the topology anchored to the
problem's supports, up to its symmetries). For each grouping it prints the keys, genomes per
key, the keys whose metrics spread by more than 1e-6 (relative to the metric's largest
magnitude in the key) and the largest spread, the keys whose genomes disagree on validity,
and — the other direction — pairs of distinct design keys whose metrics agree to 1e-6 (designs
split although the evaluator sees one structure). A topology key's spread comes from placement
when it holds several design keys; a design key's spread is the solvers' (their tolerances).
Run ``python -m analysis.benchmarks.bench_identity [--problems pillow,gridshell,scale8]
[--sample 400]`` (``scaleG`` is the scalable member with g = G, ``ellipse10`` the grown ellipse of
:mod:`analysis.benchmarks.bench_rejections`).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

from analysis.benchmarks.bench_rejections import problem as problem_named
from analysis.benchmarks.common import tune_process
from grammar_evo.design.space import as_genome, decode
from grammar_evo.search.records import RecordTask

TOL = 1e-6
FLOOR = 1e-9
"""Magnitude below which a metric counts as zero (the warp W left by a converged
planarisation is ~1e-13 m of rounding): spreads are relative to at least this."""


def evaluate_genomes(problem, sample: int | None, seed: int = 0) -> list[tuple]:
    """``(genome index, design key, topology key, metrics or None)`` of each valid decoded
    genome (all of them, or ``sample`` drawn without replacement)."""
    n = problem.space.n_genes
    indices = range(2**n)
    if sample is not None and sample < 2**n:
        indices = sorted(np.random.default_rng(seed).choice(2**n, sample, replace=False))
    # records, as a search makes them: an evaluator's exception makes the genome invalid
    task = RecordTask(problem.space, problem.evaluator, problem.objectives)
    rows = []
    for i in indices:
        design = decode(problem.space, as_genome(int(i), n))
        if design.key is None:
            continue
        record = task(int(i))
        metrics = (
            np.array([record.metrics[m] for m in sorted(record.metrics)]) if record.valid else None
        )
        rows.append((int(i), design.key, design.topology, metrics))
    return rows


def spread(values: list[np.ndarray]) -> float:
    """Largest relative spread of the metrics of one key (0 for fewer than two), relative to
    each metric's largest magnitude in the key (at least :data:`FLOOR`)."""
    if len(values) < 2:
        return 0.0
    a = np.array(values)
    return float(((a.max(0) - a.min(0)) / np.maximum(np.abs(a).max(0), FLOOR)).max())


def grouping(rows: list[tuple], column: int) -> dict[str, float]:
    """Counts of one grouping of ``rows`` by the key in ``column``."""
    groups = defaultdict(list)
    for row in rows:
        groups[row[column]].append(row)
    spreads = [spread([r[3] for r in g if r[3] is not None]) for g in groups.values()]
    mixed = sum(len({r[3] is None for r in g}) > 1 for g in groups.values())
    sizes = [len(g) for g in groups.values()]
    return {
        "keys": len(groups),
        "multi": sum(s > 1 for s in sizes),
        "mean_genomes": float(np.mean(sizes)),
        "max_genomes": max(sizes),
        "spread_keys": sum(s > TOL for s in spreads),
        "max_spread": max(spreads),
        "mixed_validity": mixed,
    }


def over_split(rows: list[tuple]) -> int:
    """Pairs of distinct design keys whose (valid) metrics agree to :data:`TOL`."""
    first = {}
    for _, key, _, metrics in rows:
        if metrics is not None:
            first.setdefault(key, metrics)
    keys = list(first)
    values = np.array([first[k] for k in keys])
    scale = np.maximum(np.abs(values).max(0), FLOOR)
    pairs = 0
    for i in range(len(keys)):
        close = np.all(np.abs(values[i + 1 :] - values[i]) <= TOL * scale, axis=1)
        pairs += int(close.sum())
    return pairs


def bench(name: str, sample: int | None) -> list[str]:
    problem = problem_named(name)
    t0 = time.perf_counter()
    rows = evaluate_genomes(problem, sample)
    seconds = time.perf_counter() - t0
    topo, design = grouping(rows, 2), grouping(rows, 1)
    placement = sum(len({r[1] for r in rows if r[2] == t}) > 1 for t in {r[2] for r in rows})
    lines = [
        f"## {name}: {len(rows)} valid genomes evaluated ({seconds:.0f} s)",
        "",
        "| key | keys | keys of several genomes | genomes per key (mean, max) | "
        f"keys spread > {TOL:g} | max spread | mixed validity |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, g in (("topology (paper)", topo), ("design", design)):
        lines.append(
            f"| {label} | {g['keys']} | {g['multi']} | {g['mean_genomes']:.1f}, "
            f"{g['max_genomes']} | {g['spread_keys']} | {g['max_spread']:.2e} | "
            f"{g['mixed_validity']} |"
        )
    lines += [
        "",
        f"topology keys holding several design keys (placement): {placement}; "
        f"pairs of design keys with metrics equal to {TOL:g} (over-split): "
        f"{over_split(rows)}",
        "",
    ]
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="pillow,gridshell,scale8")
    parser.add_argument(
        "--sample",
        type=int,
        default=None,
        help="evaluate this many genomes per problem (default: all)",
    )
    args = parser.parse_args(argv)
    tune_process()
    for name in args.problems.split(","):
        print("\n".join(bench(name, args.sample)))


if __name__ == "__main__":
    main()
