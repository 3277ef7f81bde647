"""Search power beyond enumeration: the scalable pillow (``scale``) and gridshell
(``scale_gridshell``) families.

1. ``enumerate``: every member g ≤ 20 of ``--families`` enumerated exhaustively
   (``grammar-evo enumerate``'s machinery: streamed decoding on the executor, every evaluation
   committed to a resumable store under ``runs/out/<family><g>/enumeration``). The pillow
   family's exact fronts are written to ``analysis/reference/scale<g>_front.csv``; the gridshell
   family's are checked against the stored ``scale_gridshell<g>_front.csv`` (same design keys,
   metrics within 1e-6 relative), written only where none is stored.
2. ``growth``: members too large to enumerate (``--large``), searched with real evaluations
   by the shipped screened NSGA-II and by random search for ``--seeds`` seeds, up to the last
   of ``--budgets`` unique evaluations; the front after the first b evaluations of each run
   for every budget b: its size, how many designs of the union front (all runs of that member
   at their largest budgets, each design once: :func:`union_front`) it holds, and its
   hypervolume against that union.
3. ``decode``: the share of decode + key in the time per design at g = 32.

Each writes its own section of ``analysis/scale_results.md`` between the markers
``<!-- section:NAME -->`` and ``<!-- /section:NAME -->`` (:func:`write_section`), leaving the
rest of the file (other scripts' sections, hand-written ones) as it is. Run
``python -m analysis.benchmarks.bench_scale enumerate|growth|decode [options]``.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import resource
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.benchmarks.common import tune_process
from analysis.indicators import hypervolume_ratio
from grammar_evo.config import AlgorithmConfig, TerminationConfig, parse_config
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import as_genome, decode
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.search import run_search
from grammar_evo.search.enumeration import enumeration_dir, run_enumeration
from grammar_evo.search.store import read_table

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "analysis" / "reference"
RESULTS = ROOT / "analysis" / "scale_results.md"
MAX_ENUMERATED_GENES = 20
CHECKED_FAMILIES = ("scale_gridshell",)
"""Families whose stored fronts are checked, not rewritten (computed elsewhere)."""
SHIPPED = AlgorithmConfig(name="nsga2", pop_size=12, screen=True, pool=20, neighbours=True)
"""The screened NSGA-II the shipped configs use (see ``bench_generalise``)."""


def write_section(name: str, text: str, path: Path = RESULTS) -> None:
    """Put ``text`` between the markers of section ``name`` in ``path``: replace the marked
    block if there is one, else append it; nothing else in the file changes."""
    start, end = f"<!-- section:{name} -->", f"<!-- /section:{name} -->"
    block = f"{start}\n{text.strip()}\n{end}"
    old = path.read_text() if path.exists() else ""
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.DOTALL)
    if pattern.search(old):
        new = pattern.sub(lambda _: block, old, count=1)
    else:
        new = (old.rstrip() + "\n\n" if old.strip() else "") + block + "\n"
    path.write_text(new)


def config_for(family: str, g: int, workers: int, output: Path | None = None):
    name = f"{family}{g}"
    return parse_config(
        {
            "name": name,
            "seed": 1,
            "output": str(output or ROOT / "runs" / "out" / name),
            "problem": {"name": family, "params": {"g": g}},
            "algorithm": {"name": "nsga2", "pop_size": 24},
            "operators": {"crossover": "uniform", "mutation": "bitflip"},
            "termination": {"generations": 10_000},
            "executor": {"kind": "process", "workers": workers},
        },
        ROOT,
        default_name=name,
    )


def _same_front(front: pd.DataFrame, stored: pd.DataFrame, objectives) -> str:
    """'identical' or what differs between a computed front and a stored CSV."""
    mine = front.assign(key=[k.hex() for k in front["key"]]).set_index("key")
    theirs = stored.set_index("key")
    if set(mine.index) != set(theirs.index):
        return (
            f"DIFFERENT keys: {len(set(mine.index) - set(theirs.index))} new, "
            f"{len(set(theirs.index) - set(mine.index))} missing"
        )
    a = mine.loc[theirs.index, list(objectives)].to_numpy(dtype=float)
    b = theirs[list(objectives)].to_numpy(dtype=float)
    worst = float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))
    return f"identical keys, metrics within {worst:.1e} relative" + (
        "" if worst <= 1e-6 else " (MORE than 1e-6)"
    )


def enumerated_row(family: str, g: int, workers: int, stored: bool = False) -> dict:
    """Enumerate member g (resuming stored work; with ``stored``, only read the stored
    enumeration); write or check its reference front."""
    config = config_for(family, g, workers)
    problem = get_problem(family, g=g)
    objectives = list(problem.objectives)
    t0 = time.perf_counter()
    if not stored:
        run_enumeration(config, resume=True)
    seconds = time.perf_counter() - t0
    designs = read_table(enumeration_dir(config), "designs")
    valid = designs[designs["valid"]].reset_index(drop=True)
    front = valid[non_dominated_mask(valid[objectives].to_numpy(dtype=float))]
    out = REFERENCE / f"{family}{g}_front.csv"
    table = front[["design", "genome", *objectives]].assign(key=[k.hex() for k in front["key"]])
    if family in CHECKED_FAMILIES and out.exists():
        check = _same_front(front, pd.read_csv(out), objectives)
    else:
        table.to_csv(out, index=False)
        check = f"written to {out.relative_to(ROOT)}"
    return {
        "family": family,
        "g": g,
        "genomes": 2**g,
        "designs": len(designs),
        "valid": len(valid),
        "front": len(front),
        "this run's s": round(seconds, 1),
        "reference front": check,
    }


def front_after(designs: pd.DataFrame, objectives, budget: int) -> pd.DataFrame:
    """The rows of the valid designs among a run's first ``budget`` evaluations that none of
    them dominates."""
    first = designs.sort_values("eval_order").head(budget)
    valid = first[first["valid"]]
    return valid[non_dominated_mask(valid[objectives].to_numpy(dtype=float))]


def against_union(front: pd.DataFrame, union: pd.DataFrame, objectives) -> dict:
    """A run's front (rows) against the union front: its size, its designs on the union
    (by key), the union's size and the hypervolume ratio of the front to the union's."""
    keys = set(union["key"])
    F, U = (t[objectives].to_numpy(dtype=float) for t in (front, union))
    return {
        "front": len(front),
        # not Series.isin: it compares bytes as numpy strings, which drop trailing NULs
        "in union front": sum(k in keys for k in front["key"]),
        "union front": len(union),
        "hv vs union": hypervolume_ratio(F, U),
    }


def union_front(fronts, objectives) -> pd.DataFrame:
    """The designs of ``fronts`` (run fronts' rows) that none of them dominates, one row per
    design key (the first front's metrics): runs that found one design evaluated it from
    different genomes, so its copies agree only within the solvers' tolerances, are mostly
    mutually non-dominated and would each count as a point of the union."""
    rows = pd.concat(fronts).drop_duplicates("key")
    return rows[non_dominated_mask(rows[objectives].to_numpy(dtype=float))]


TIMING = "timing.json"
"""Beside a growth run's store: the wall and worker CPU seconds of the session that made it."""
FIRST_BUDGET = 1_000
"""Growth runs of up to this many evaluations live in ``<method>-<seed>``, longer ones in
``<method>-<seed>-<budget>``: resuming a stored run replays it, and the first 1 000-evaluation
stores are not all replayable by the current search (seed 1 ran before the screened pool was
bounded), so a longer run starts afresh beside them instead of resuming or overwriting them."""


def run_dir(family: str, g: int, method: str, seed: int, budget: int) -> Path:
    """The directory of the growth run of ``method`` (a label of :func:`growth_rows`) and
    ``seed`` on member g up to ``budget`` unique evaluations."""
    name = f"{method.split()[0]}-{seed}"
    if budget > FIRST_BUDGET:
        name += f"-{budget}"
    return ROOT / "runs" / "out" / f"{family}{g}" / name


def _stored_run(out: Path, budget: int) -> tuple[pd.DataFrame, float, float] | None:
    """The designs, wall and worker CPU seconds (NaN if not recorded) of a finished run
    stored in ``out`` that has evaluated ``budget`` unique designs, or None."""
    try:
        designs = read_table(out, "designs")
        status = read_table(out, "run").iloc[0]["status"]
    except ConfigError:  # no store there yet
        return None
    if status != "completed" or len(designs) < budget:
        return None
    timing = out / TIMING
    t = json.loads(timing.read_text()) if timing.exists() else {}
    return designs, t.get("wall", np.nan), t.get("worker_cpu", np.nan)


METHODS = {"screened NSGA-II": SHIPPED, "random": AlgorithmConfig(name="random", pop_size=24)}
"""The growth runs' searches by label; a label's first word names it on the command line."""


def growth_rows(
    family: str,
    g: int,
    budgets,
    seeds,
    workers: int,
    stored: bool = False,
    methods=("screened", "random"),
) -> list[dict]:
    """Screened NSGA-II and random search with real evaluations; the front after each budget.

    With ``stored``, only the runs already finished are read (none is run or resumed), each
    for the budgets it reached. ``methods`` (first words of :data:`METHODS`' labels) picks the
    searches. The union front is that of every run at its largest budget."""
    problem = get_problem(family, g=g)
    objectives = list(problem.objectives)
    runs = {}
    for label, algorithm in METHODS.items():
        if label.split()[0] not in methods:
            continue
        for seed in seeds:
            if stored:  # the longest finished run of the seed
                outs = dict.fromkeys(
                    run_dir(family, g, label, seed, b) for b in sorted(budgets, reverse=True)
                )
                found = (_stored_run(out, min(budgets)) for out in outs)
                done = next((d for d in found if d is not None), None)
                if done is not None:
                    runs[label, seed] = done
                continue
            out = run_dir(family, g, label, seed, max(budgets))
            cfg = replace(
                config_for(family, g, workers, out),
                algorithm=algorithm,
                termination=TerminationConfig(unique_evaluations=max(budgets)),
            )
            done = _stored_run(out, max(budgets))
            if done is not None:  # replaying a finished run would only decode it again
                runs[label, seed] = done
                continue
            t0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
            run_search(cfg, seed, resume=True)
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            wall, cpu = time.perf_counter() - t0, c1.ru_utime - c0.ru_utime
            (out / TIMING).write_text(json.dumps({"wall": wall, "worker_cpu": cpu}))
            runs[label, seed] = (read_table(out, "designs"), wall, cpu)
    if not runs:
        return []
    union = union_front(
        [front_after(d, objectives, len(d)) for d, _, _ in runs.values()], objectives
    )
    rows = []
    for (label, seed), (designs, wall, worker_cpu) in runs.items():
        for b in (b for b in budgets if b <= len(designs)):
            front = front_after(designs, objectives, b)
            rows.append(
                {
                    "family": family,
                    "g": g,
                    "method": label,
                    "seed": seed,
                    "budget": b,
                    **against_union(front, union, objectives),
                    "run wall s": np.round(wall),
                    "worker CPU s": np.round(worker_cpu),
                }
            )
    return rows


def growth_medians(table: pd.DataFrame) -> pd.DataFrame:
    """Per member, method and budget: the median over seeds of the front, its designs on the
    union front and its hypervolume against that front, with the number of seeds."""
    keys = ["g", "method", "budget"]
    cols = ["front", "in union front", "union front", "hv vs union"]
    out = table.groupby(keys)[cols].median()
    out["seeds"] = table.groupby(keys).size()
    return out.reset_index().round(4)


def decode_share(g: int, samples: int = 30) -> dict:
    """Median decode + key time of random genomes against evaluation time of valid ones."""
    problem = get_problem("scale", g=g)
    rng = random.Random(0)
    genomes = [as_genome(rng.getrandbits(g), g) for _ in range(samples)]
    t_decode, designs = [], []
    for genome in genomes:
        t0 = time.process_time()
        d = decode(problem.space, genome)
        if d.valid:
            canonical_key(d.mesh)
        t_decode.append(time.process_time() - t0)
        if d.valid:
            designs.append(d)
    t_eval = []
    for d in designs[:10]:
        t0 = time.process_time()
        problem.evaluator.evaluate(d.mesh)
        t_eval.append(time.process_time() - t0)
    dec, ev = statistics.median(t_decode), statistics.median(t_eval)
    return {
        "g": g,
        "decode_ms": dec * 1e3,
        "evaluate_ms": ev * 1e3,
        "decode_share": dec / (dec + ev),
    }


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", choices=("enumerate", "growth", "decode"))
    parser.add_argument("--families", default="scale,scale_gridshell")
    parser.add_argument("--g", default="8,12,16", help="members to enumerate (≤ 20)")
    parser.add_argument("--large", default="24,32", help="members searched at budgets")
    parser.add_argument("--budgets", default="1000,5000")
    parser.add_argument("--seeds", default="1")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--methods", default="screened,random", help="growth searches to run")
    parser.add_argument(
        "--stored", action="store_true", help="read stored stores (finished runs) only"
    )
    args = parser.parse_args(argv)
    tune_process()  # as in a search worker
    families = args.families.split(",")
    if args.part == "enumerate":
        rows = [
            enumerated_row(f, g, args.workers, args.stored)
            for f in families
            for g in _ints(args.g)
            if g <= MAX_ENUMERATED_GENES
        ]
        text = "## Enumerated members of both families: counts and reference fronts\n\n"
        text += pd.DataFrame(rows).to_markdown(index=False)
        write_section("enumerated", text)
    elif args.part == "growth":
        for family in families:
            rows = [
                r
                for g in _ints(args.large)
                for r in growth_rows(
                    family,
                    g,
                    _ints(args.budgets),
                    _ints(args.seeds),
                    args.workers,
                    args.stored,
                    args.methods.split(","),
                )
            ]
            table = pd.DataFrame(rows)
            text = (
                f"## {family}: members too large to enumerate (real evaluations, seeds "
                f"{args.seeds}; `seeds`: the runs each median is over)\n\n`union front`: the "
                "designs no design of any run of the member dominates, each counted once; each "
                "seed's longest finished run, read at every budget it reached.\n\nMedians over "
                "the seeds:\n\n"
                + growth_medians(table).to_markdown(index=False)
                + "\n\nEvery run:\n\n"
                + table.round(4).to_markdown(index=False)
            )
            write_section(f"growth-{family}", text)
    else:
        text = "## Decode + key against evaluation at g = 32 (CPU time, medians)\n\n"
        text += pd.DataFrame([decode_share(32)]).round(4).to_markdown(index=False)
        write_section("decode", text)
    print(RESULTS.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
