"""Benchmark of the exhaustive baseline: each problem's whole enumeration on local processes.

Decode every genome, deduplicate by design key, evaluate each unique design once, build the
tables; then (separately) write the tables and the gallery figure. Target: the enumeration
(decode, dedup, evaluate, tables) ≤ 10 s on 2 cores. Prints the time per stage, the counts
beside the paper's, and the ratio to the target.
Run ``python -m analysis.benchmarks.bench_enumeration [--problems gridshell,pillow]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from analysis.baseline import comparison_with_paper, enumerate_problem, write_baseline
from analysis.benchmarks.common import tune_process
from grammar_evo.design.registry import get_problem
from grammar_evo.search.executors import ProcessExecutor

TARGET_SECONDS = 10.0


def bench(name: str, workers: int) -> list[str]:
    problem = get_problem(name)
    with ProcessExecutor(workers) as ex:
        ex.map(abs, [0] * workers)  # start the workers outside the timing
        t0 = time.perf_counter()
        result = enumerate_problem(problem, ex)
        total = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t1 = time.perf_counter()
        write_baseline(result, tmp)
        written = time.perf_counter() - t1
    stages = ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items())
    verdict = "ok" if total <= TARGET_SECONDS else "MISSED"
    return [
        f"## {name}: {2**problem.space.n_genes} genomes, {len(result.table)} unique designs",
        "",
        f"enumeration {total:.2f} s on {workers} workers ({stages}); target "
        f"{TARGET_SECONDS:.0f} s, ratio {total / TARGET_SECONDS:.2f} {verdict}",
        f"writing tables and gallery: {written:.2f} s",
        "",
        comparison_with_paper(result).to_markdown(),
        "",
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="gridshell,pillow")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    tune_process()  # as in a search worker
    lines = []
    for name in args.problems.split(","):
        lines += bench(name, args.workers)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
