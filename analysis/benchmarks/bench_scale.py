"""Search power beyond enumeration: the scalable pillow family (``problems/scale.py``).

For every member g:

1. where 2^g ≤ 2^20, the exhaustive enumeration (``grammar-evo enumerate``'s machinery:
   streamed decoding on the executor, every evaluation committed to a resumable store under
   ``runs/out/scale<g>/enumeration``), its exact front written as reference data to
   ``analysis/reference/scale<g>_front.csv``, and the peak memory of the process;
2. NSGA-II (duplicates by design key), the surrogate-assisted search
   (:class:`grammar_evo.search.surrogate.SurrogateSearch`) and random search over ``--seeds``
   seeds with the same budget of unique evaluations (``--budget-share`` of the valid unique
   designs, default 10 %), their evaluations served from the enumeration's records by design
   key so every method sees the same metrics: median recall of the exact Pareto designs,
   hypervolume ratio, unique evaluations and time (driver time plus the recorded evaluation
   seconds);
3. where the space is too large to enumerate: the front found by NSGA-II at budgets of
   ``--budgets`` unique evaluations (real evaluations), and how much each step adds (new front
   designs, hypervolume of the last front against the union of fronts);
4. the share of decode + key in the time per design at g = 32 (decode of random genomes
   against evaluation of valid ones).

Prints a Markdown table and writes it to ``analysis/scale_results.md``.
Run ``python -m analysis.benchmarks.bench_scale [--g 8,12,16] [--seeds 10]``.
"""

from __future__ import annotations

import argparse
import random
import resource
import shutil
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.benchmarks.bench_search import Lookup
from analysis.benchmarks.common import tune_process
from analysis.indicators import hypervolume_ratio, recall
from grammar_evo.config import AlgorithmConfig, TerminationConfig, parse_config
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import as_genome, decode
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.search import run_search
from grammar_evo.search.enumeration import enumeration_dir, run_enumeration
from grammar_evo.search.executors import SerialExecutor
from grammar_evo.search.store import read_table

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "analysis" / "reference"
MAX_ENUMERATED_GENES = 20


def config_for(g: int, workers: int, pop_size: int = 24):
    return parse_config(
        {
            "name": f"scale{g}",
            "seed": 1,
            "output": str(ROOT / "runs" / "out" / f"scale{g}"),
            "problem": {"name": "scale", "params": {"g": g}},
            "algorithm": {"name": "nsga2", "pop_size": pop_size},
            "operators": {"crossover": "uniform", "mutation": "bitflip"},
            "termination": {"generations": 10_000},
            "executor": {"kind": "process", "workers": workers},
        },
        ROOT,
        default_name=f"scale{g}",
    )


def exact_reference(g: int, config, objectives) -> tuple[pd.DataFrame, set[bytes], float]:
    """Enumerate (resuming any stored work); return the designs, the exact front's keys and
    the enumeration's wall time."""
    t0 = time.perf_counter()
    run_enumeration(config, resume=True)
    seconds = time.perf_counter() - t0
    designs = read_table(enumeration_dir(config), "designs")
    valid = designs[designs["valid"]].reset_index(drop=True)
    mask = non_dominated_mask(valid[list(objectives)].to_numpy(dtype=float))
    front = valid[mask]
    REFERENCE.mkdir(parents=True, exist_ok=True)
    out = front[["design", "genome", *objectives]].assign(key=[k.hex() for k in front["key"]])
    out.to_csv(REFERENCE / f"scale{g}_front.csv", index=False)
    return designs, set(front["key"]), seconds


class _Record:
    """A stored design as the Lookup evaluator expects it."""

    def __init__(self, row, objectives):
        self.metrics = {m: float(row[m]) for m in objectives}
        self.valid = bool(row["valid"])
        self.reason = row["reason"]
        self.seconds = float(row["seconds"])


def searched(config, problem, records, algorithm, seed, budget, out: Path) -> dict:
    """One search served from ``records``; the keys it evaluated, its time, its count."""
    lookup = DesignProblem(
        problem.name,
        problem.space,
        Lookup(records, problem.evaluator.descriptors),
        problem.objectives,
    )
    shutil.rmtree(out, ignore_errors=True)  # a served search is cheap: always start afresh
    cfg = replace(
        config,
        algorithm=algorithm,
        termination=TerminationConfig(generations=10_000, unique_evaluations=budget),
        output=out,
    )
    t0 = time.perf_counter()
    run_search(cfg, seed, executor=SerialExecutor(), problem=lookup)
    driver = time.perf_counter() - t0
    designs = read_table(out, "designs")
    # the last generation may overshoot the budget: count only the first `budget` evaluations
    if "eval_order" in designs:
        designs = designs.sort_values("eval_order")
    keys = list(designs["key"])[:budget]
    return {
        "keys": keys,
        "unique": len(keys),
        "seconds": driver + sum(records[k].seconds for k in keys),
    }


def indicators(keys, records, exact, objectives) -> tuple[float, float]:
    exact_F = np.array([list(records[k].metrics.values()) for k in exact])
    found = [k for k in keys if records[k].valid]
    found_F = np.array([list(records[k].metrics.values()) for k in found]).reshape(
        -1, len(objectives)
    )
    return recall(found, exact), hypervolume_ratio(found_F, exact_F)


def enumerated_row(g: int, seeds: int, share: float, workers: int) -> dict:
    config = config_for(g, workers)
    problem = get_problem("scale", g=g)
    designs, exact, enum_seconds = exact_reference(g, config, problem.objectives)
    records = {row["key"]: _Record(row, problem.objectives) for _, row in designs.iterrows()}
    n_valid = int(designs["valid"].sum())
    budget = max(problem.space.n_genes, int(share * n_valid))
    # a population of at most a quarter of the budget leaves NSGA-II a few generations
    pop = max(4, min(24, budget // 4))
    rows = {}
    # the surrogate refits every generation: small generations, a large screened pool
    methods = (
        ("nsga2", AlgorithmConfig(name="nsga2", pop_size=pop)),
        ("surrogate", AlgorithmConfig(name="surrogate", pop_size=max(4, min(12, pop)), pool=40)),
        ("random", AlgorithmConfig(name="random", pop_size=pop)),
    )
    for label, algorithm in methods:
        runs = []
        for seed in range(1, seeds + 1):
            r = searched(
                config,
                problem,
                records,
                algorithm,
                seed,
                budget,
                ROOT / "runs" / "out" / f"scale{g}" / f"{label}-{seed}",
            )
            rec, hv = indicators(r["keys"], records, exact, problem.objectives)
            runs.append({"recall": rec, "hv": hv, "unique": r["unique"], "seconds": r["seconds"]})
        rows[label] = {k: statistics.median(x[k] for x in runs) for k in runs[0]}
    return {
        "g": g,
        "genomes": 2**g,
        "designs": len(designs),
        "valid": n_valid,
        "front": len(exact),
        "budget": budget,
        "enumeration_s": enum_seconds,
        "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        **{f"{m}_{k}": v for m, d in rows.items() for k, v in d.items()},
    }


def budget_rows(g: int, budgets: list[int], workers: int) -> list[dict]:
    """NSGA-II on a space too large to enumerate, continued (resumed) budget after budget."""
    config = config_for(g, workers)
    problem = get_problem("scale", g=g)
    out, previous, fronts = [], set(), []
    for budget in budgets:
        cfg = replace(
            config, termination=TerminationConfig(generations=10_000, unique_evaluations=budget)
        )
        t0 = time.perf_counter()
        run_search(cfg, 1, resume=True)
        seconds = time.perf_counter() - t0
        designs = read_table(cfg.output, "designs")
        valid = designs[designs["valid"]]
        mask = non_dominated_mask(valid[list(problem.objectives)].to_numpy(dtype=float))
        front = set(valid["key"][mask])
        fronts.append(valid[mask][list(problem.objectives)].to_numpy(dtype=float))
        out.append(
            {
                "g": g,
                "budget": budget,
                "unique": len(designs),
                "front": len(front),
                "new_front_designs": len(front - previous),
                "seconds": seconds,
            }
        )
        previous = front
    union = np.vstack(fronts)
    union = union[non_dominated_mask(union)]
    for row, F in zip(out, fronts, strict=True):
        row["hv_vs_union"] = hypervolume_ratio(F, union)
    return out


def decode_share(g: int, samples: int = 30) -> dict:
    """Median decode + key time of random genomes against evaluation time of valid ones."""
    problem = get_problem("scale", g=g)
    rng = random.Random(0)
    genomes = [as_genome(rng.getrandbits(g), g) for _ in range(samples)]
    t_decode, designs = [], []
    for genome in genomes:
        t0 = time.perf_counter()
        d = decode(problem.space, genome)
        if d.valid:
            canonical_key(d.mesh)
        t_decode.append(time.perf_counter() - t0)
        if d.valid:
            designs.append(d)
    t_eval = []
    for d in designs[:10]:
        t0 = time.perf_counter()
        problem.evaluator.evaluate(d.mesh)
        t_eval.append(time.perf_counter() - t0)
    dec, ev = statistics.median(t_decode), statistics.median(t_eval)
    return {
        "g": g,
        "decode_ms": dec * 1e3,
        "evaluate_ms": ev * 1e3,
        "decode_share": dec / (dec + ev),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--g", default="8,12,16", help="members to enumerate (≤ 20)")
    parser.add_argument("--large", default="24,32", help="members searched at budgets")
    parser.add_argument("--budgets", default="1000,5000,20000")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--budget-share", type=float, default=0.10)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    tune_process()  # as in a search worker
    lines = ["# Beyond enumeration: the scalable pillow family", ""]
    enumerated = [int(g) for g in args.g.split(",") if g]
    if enumerated:
        rows = [
            enumerated_row(g, args.seeds, args.budget_share, args.workers)
            for g in enumerated
            if g <= MAX_ENUMERATED_GENES
        ]
        lines += [
            f"## Enumerated members ({args.seeds} seeds, medians; budget = "
            f"{args.budget_share:.0%} of the valid unique designs)",
            "",
            pd.DataFrame(rows).round(4).to_markdown(index=False),
            "",
        ]
    large = [int(g) for g in args.large.split(",") if g]
    if large:
        budgets = [int(b) for b in args.budgets.split(",")]
        rows = [r for g in large for r in budget_rows(g, budgets, args.workers)]
        lines += [
            "## Members too large to enumerate (NSGA-II, seed 1, real evaluations)",
            "",
            pd.DataFrame(rows).round(4).to_markdown(index=False),
            "",
        ]
    share = decode_share(32)
    lines += [
        "## Decode + key against evaluation at g = 32 (medians)",
        "",
        pd.DataFrame([share]).round(4).to_markdown(index=False),
        "",
    ]
    text = "\n".join(lines)
    print(text)
    (ROOT / "analysis" / "scale_results.md").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
