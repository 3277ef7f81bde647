"""Benchmark of the topological distance on the Table 1 configurations of Oval et al.

For each configuration (tests/algebra_cases.py): the median time of the fast search (cold: its
memo is cleared before every run) and of the plain Algorithm 1 in the same run, the number of
isomorphism checks of each (plain: VF2 tests between deletion results, the paper's count;
fast: canonical keys computed after the signature filter) and the number of candidate pairs
(plain: clean pairs; fast: previewed pairs), beside the paper's time and checks. Times are
CPU times of this process (``time.process_time``), which a busy shared machine disturbs less
than wall time; the wall-clock medians are printed too, with the load average.

Then the case of issue #13 that has no answer in reasonable time, a 10 × 10 grid against a
3 × 7 grid (20 and 10 strips; C(20, 10) = 184 756 sets to preview at level 0 alone), searched
with a time limit (``--grid-limit``, default 5 s) and a progress callback: it prints when the
search stopped against the limit (target: within 10 % of it), the work done, the progress
reports and the bounds of the partial result. Run from the repository root::

    python -m analysis.benchmarks.bench_distance [--repeat 15] [--plain-repeat 3] [--grid-limit 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from grammar_evo.algebra import distance  # noqa: E402
from grammar_evo.algebra._search import clear_cache  # noqa: E402
from grammar_evo.errors import SearchLimitError  # noqa: E402
from grammar_evo.mesh.primitives import grid  # noqa: E402
from tests import algebra_cases as cases  # noqa: E402


def _median_time(fn, repeat: int, cold: bool) -> tuple[float, float, object]:
    """Median CPU and wall times of ``repeat`` calls, and the last result."""
    cpu, wall = [], []
    result = None
    for _ in range(repeat):
        if cold:
            clear_cache()
        t, w = time.process_time(), time.perf_counter()
        result = fn()
        cpu.append(time.process_time() - t)
        wall.append(time.perf_counter() - w)
    return statistics.median(cpu), statistics.median(wall), result


def run(repeat: int, plain_repeat: int) -> list[dict]:
    """Return one row per Table 1 configuration."""
    rows = []
    for name, paper in sorted(cases.PAPER_TABLE1.items()):
        m1, m2 = getattr(cases, f"table1_{name}")()
        t_fast, w_fast, fast = _median_time(lambda a=m1, b=m2: distance(a, b), repeat, cold=True)
        t_plain, w_plain, plain = _median_time(
            lambda a=m1, b=m2: distance(a, b, fast=False), plain_repeat, cold=False
        )
        assert (fast.distance, fast.n0, fast.k) == (plain.distance, plain.n0, plain.k)
        rows.append(
            dict(
                case=f"10({name})",
                config=(fast.n1, fast.n2, fast.n0, fast.k, fast.distance, fast.n_matches),
                classes=len(fast.submeshes),
                paper_s=paper["time"],
                plain_s=t_plain,
                fast_s=t_fast,
                plain_wall=w_plain,
                fast_wall=w_fast,
                x_paper=paper["time"] / t_fast,
                x_plain=t_plain / t_fast,
                paper_checks=paper["checks"],
                plain_checks=plain.n_checks,
                fast_checks=fast.n_checks,
                pairs=fast.n_candidate_pairs,
            )
        )
    return rows


def limited_grids(seconds: float) -> str:
    """The 10 × 10 against 3 × 7 grid distance under a time limit: a summary line."""
    clear_cache()
    reports = []
    start = time.perf_counter()
    try:
        result = distance(grid(10, 10), grid(3, 7), max_seconds=seconds, progress=reports.append)
    except SearchLimitError as err:
        stopped = time.perf_counter() - start
        over = stopped / seconds - 1
        return (
            f"10 × 10 vs 3 × 7 grids, max_seconds={seconds:g}: stopped after "
            f"{stopped:.2f} s ({over:+.0%} over the limit, target ≤ +10 %), level "
            f"{err.level}, {err.nodes} nodes, {len(reports)} progress reports; distance "
            f"between {err.lower_bound} and {err.upper_bound}"
        )
    return (
        f"10 × 10 vs 3 × 7 grids: finished within {seconds:g} s "
        f"({time.perf_counter() - start:.2f} s): distance {result.distance}"
    )


def markdown(rows: list[dict]) -> str:
    """Return the rows as a markdown table."""
    head = (
        "| case | (n1,n2,n0,k,d,#sub) | classes | paper s | plain s | fast s | ×paper | "
        "×plain | wall plain / fast s | paper checks | plain VF2 | fast keys | "
        "pairs plain / fast |"
    )
    lines = [head, "|" + "---|" * 13]
    for r in rows:
        n0 = "–" if r["config"][2] is None else r["config"][2]
        cfg = "({}, {}, {}, {}, {}, {})".format(*r["config"][:2], n0, *r["config"][3:])
        lines.append(
            f"| {r['case']} | {cfg} | {r['classes']} | {r['paper_s']:.3g} | "
            f"{r['plain_s']:.3g} | {r['fast_s']:.3g} | {r['x_paper']:.0f} | "
            f"{r['x_plain']:.1f} | {r['plain_wall']:.3g} / {r['fast_wall']:.3g} | "
            f"{r['paper_checks']} | {r['plain_checks']} | {r['fast_checks']} | "
            f"{r['plain_checks']} / {r['pairs']} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="runs of the fast search")
    parser.add_argument("--plain-repeat", type=int, default=3, help="runs of the plain search")
    parser.add_argument(
        "--grid-limit",
        type=float,
        default=5.0,
        help="time limit (s) of the 10 × 10 vs 3 × 7 grid distance",
    )
    args = parser.parse_args(argv)
    rows = run(args.repeat, args.plain_repeat)
    print(markdown(rows))
    print(f"\nload average (1, 5, 15 min): {os.getloadavg()}, {os.cpu_count()} CPUs")
    worst = min(r["x_paper"] for r in rows)
    e = next(r for r in rows if r["case"] == "10(e)")
    print(
        f"slowest speed-up over the paper: {worst:.0f}x (target 100x); "
        f"10(e): {e['fast_s']:.4f} s (target < 0.1 s)"
    )
    print(limited_grids(args.grid_limit))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
