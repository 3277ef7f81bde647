"""Search benchmark: evaluations and time to recover the exact Pareto front, and parallel speed-up.

For each problem, in one run:

1. the exhaustive enumeration gives every design and the exact front (valid, non-dominated,
   ties kept) — evaluated on 1 worker, then again on 2 (the batch speed-up);
2. over ``--seeds`` seeds, three searches run until every exact-front design has been
   evaluated: grammar_evo's NSGA-II (duplicates by design key, evaluated designs rejected),
   pymoo's NSGA-II with its default genome-based duplicate elimination, and random search
   (unseen designs). Their evaluations are served from the enumeration's records (a lookup by
   design key, so every method sees the same metrics), and their time is the measured driver
   time plus the measured evaluation seconds of the designs they evaluate: with the cache,
   each unique design once; pymoo alone (no cache) pays for every individual, estimated as
   ``n_eval`` × the mean evaluation seconds;
3. one live search (real evaluations, the config's termination) on 1 and on 2 worker
   processes: the wall times, their ratio, and whether the stores are identical.

A calibration first measures what speed-up 2 processes get on pure CPU work on this machine.

Run ``python -m analysis.benchmarks.bench_search [--problems gridshell,pillow] [--seeds 10]``.
Timings depend on the machine's load; the evaluation counts do not.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from pymoo.core.termination import Termination

from analysis.benchmarks.common import tune_process
from grammar_evo.config import (
    AlgorithmConfig,
    ExecutorConfig,
    OperatorsConfig,
    TerminationConfig,
    load_config,
)
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import as_genome
from grammar_evo.evaluators.descriptors import mesh_features
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.search import Evaluations, run_search
from grammar_evo.search.algorithms import handles_constraints, make_algorithm
from grammar_evo.search.cache import Decoded
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.executors import ProcessExecutor, SerialExecutor
from grammar_evo.search.operators import make_operators
from grammar_evo.search.problem import DesignSearchProblem
from grammar_evo.search.store import store_contents
from grammar_evo.search.termination import make_termination

RUNS = Path(__file__).resolve().parents[2] / "runs"
METHODS = {
    "grammar_evo NSGA-II (keys)": AlgorithmConfig(name="nsga2"),
    "pymoo NSGA-II (genomes)": AlgorithmConfig(
        name="nsga2", duplicates="genome", reject_evaluated=False
    ),
    "random search": AlgorithmConfig(name="random"),
}


@dataclass(frozen=True)
class LookupEvaluation:
    metrics: dict
    valid: bool
    reason: str | None


@dataclass(frozen=True)
class Lookup:
    """An evaluator answering from stored records, by design key; ``describe`` gives the
    descriptors of the evaluator the records came from."""

    records: dict
    describe: Callable | None = None

    def evaluate(self, mesh):
        r = self.records[canonical_key(mesh)]
        return LookupEvaluation(r.metrics, r.valid, r.reason)

    def descriptors(self, mesh):
        return self.describe(mesh) if self.describe else mesh_features(mesh)


class ServedEvaluations(Evaluations):
    """A run's evaluations served from an enumeration: every record is known beforehand and
    every genome's decoding is looked up (``decoded``: genome → :class:`Decoded`; a genome
    missing from it decoded to no design), so a search costs neither evaluations nor decodes.
    ``n_decoded`` counts the distinct genomes the search had decoded: what it would pay for
    in decoding when run for real."""

    def __init__(self, problem: DesignProblem, records: dict, decoded: dict):
        super().__init__(problem, cache=records)
        self.table = decoded
        self.n_decoded = 0

    def decode(self, genome) -> Decoded:
        found = self._decoded.get(genome)
        if found is None:
            found = self.table.get(genome, _NO_DESIGN)
            self._decoded[genome] = found
            self.n_decoded += 1
        return found


# the enumeration stores no reason for a genome without a design: one shared reason
_NO_DESIGN = Decoded(None, "invalid genome (no design)")


def served_search(
    problem: DesignProblem,
    records: dict,
    decoded: dict,
    algorithm: AlgorithmConfig,
    seed: int,
    budget: int,
    operators: OperatorsConfig | None = None,
) -> tuple[list[bytes], int]:
    """Run ``algorithm`` on ``problem`` until ``budget`` unique designs are evaluated, every
    evaluation and decoding served (:class:`ServedEvaluations`); return the first ``budget``
    design keys evaluated, in order, and the genomes decoded. Same algorithm objects and
    generation loop as a run (ask, evaluate, tell), without a store."""
    evaluations = ServedEvaluations(problem, records, decoded)
    pymoo_problem = DesignSearchProblem(
        problem, evaluations, constrained=handles_constraints(algorithm)
    )
    ops = make_operators(operators or OperatorsConfig(), problem.space.n_genes)
    engine = make_algorithm(algorithm, ops, pymoo_problem)
    termination = make_termination(
        TerminationConfig(generations=100_000, unique_evaluations=budget)
    )
    engine.setup(pymoo_problem, seed=seed, termination=termination)
    while engine.has_next():
        pop = engine.ask()
        if pop is None or len(pop) == 0:
            break
        engine.evaluator.eval(pymoo_problem, pop, algorithm=engine)
        engine.tell(infills=pop)
    return list(evaluations.run_designs)[:budget], evaluations.n_decoded


class FrontRecovered(Termination):
    """Stops once the run has evaluated every design of ``keys``."""

    def __init__(self, keys):
        super().__init__()
        self.keys = frozenset(keys)

    def _update(self, algorithm) -> float:
        seen = algorithm.problem.evaluations.run_designs
        return sum(k in seen for k in self.keys) / len(self.keys)


def enumerate_problem(problem: DesignProblem, workers: int):
    """Every design's record (representative: smallest genome) and the wall time."""
    found = decode_all(problem.space)
    reps = [(k, as_genome(i, problem.space.n_genes)) for k, i in found.representatives()]
    with ProcessExecutor(workers) as ex:
        evaluations = Evaluations(problem, ex)
        t0 = time.perf_counter()
        evaluations.evaluate_keys(reps, 0)
        seconds = time.perf_counter() - t0
    return evaluations.cache, seconds


def _same(a: dict, b: dict) -> bool:
    """Equal metrics, NaN (an invalid design's) equal to NaN."""
    return a.keys() == b.keys() and np.array_equal(
        [a[k] for k in a], [b[k] for k in a], equal_nan=True
    )


def exact_front(records, objectives) -> set[bytes]:
    valid = [r for r in records.values() if r.valid]
    mask = non_dominated_mask(np.array([r.objectives(objectives) for r in valid]))
    return {r.key for r, keep in zip(valid, mask, strict=True) if keep}


def search_to_front(config, problem, records, front, algorithm, seed, out: Path):
    lookup = DesignProblem(problem.name, problem.space, Lookup(records), problem.objectives)
    cfg = replace(
        config,
        algorithm=replace(algorithm, pop_size=config.algorithm.pop_size),
        termination=TerminationConfig(generations=500),
        output=out,
    )
    t0 = time.perf_counter()
    r = run_search(
        cfg,
        seed,
        executor=SerialExecutor(),
        problem=lookup,
        extra_termination=(FrontRecovered(front),),
    )
    driver = time.perf_counter() - t0
    keys = [k for k in records if records[k].design in _designs(out)]
    unique_seconds = sum(records[k].seconds for k in keys)
    mean = statistics.fmean(rec.seconds for rec in records.values())
    recovered = front <= set(keys)
    return {
        "recovered": recovered,
        "unique": r.unique_designs,
        "n_eval": r.n_eval,
        "generations": r.generations,
        "seconds_cached": driver + unique_seconds,
        "seconds_uncached": driver + r.n_eval * mean,
    }


def _designs(run_dir: Path) -> set[str]:
    from grammar_evo.search.store import read_table

    return set(read_table(run_dir, "designs")["design"])


def live_speedup(config, tmp: Path) -> dict:
    out = {}
    for workers in (1, 2):
        cfg = replace(
            config,
            output=tmp / f"live-{workers}",
            executor=ExecutorConfig("process", workers, None),
        )
        t0 = time.perf_counter()
        with ProcessExecutor(workers) as ex:
            r = run_search(cfg, executor=ex)
        out[workers] = (time.perf_counter() - t0, r.unique_designs)
    same = store_contents(tmp / "live-1") == store_contents(tmp / "live-2")
    return {"t1": out[1][0], "t2": out[2][0], "unique": out[1][1], "identical": same}


def burn(n: int) -> int:
    """A pure CPU task (for the calibration)."""
    return sum(i * i for i in range(n))


def calibration() -> float:
    """The speed-up of 2 worker processes over 1 on pure CPU work: what the machine allows
    (other load on the cores lowers it)."""
    times = []
    for workers in (1, 2):
        with ProcessExecutor(workers) as ex:
            ex.map(burn, [1] * workers)
            t0 = time.perf_counter()
            ex.map(burn, [1_000_000] * 16)
            times.append(time.perf_counter() - t0)
    return times[0] / times[1]


def median_row(rows: list[dict], key: str) -> str:
    values = [r[key] for r in rows]
    return f"{statistics.median(values):.4g} ({min(values):.4g}–{max(values):.4g})"


def bench(name: str, seeds: int, tmp: Path) -> list[str]:
    config = load_config(RUNS / f"{name}.toml")
    problem = get_problem(config.problem.name, **config.problem.params)
    records, t1 = enumerate_problem(problem, 1)
    records2, t2 = enumerate_problem(problem, 2)
    same = all(_same(records[k].metrics, records2[k].metrics) for k in records)
    front = exact_front(records, problem.objectives)
    lines = [
        f"## {name}: {problem.space.n_genes} genes, {len(records)} designs, exact front "
        f"{len(front)} designs",
        "",
        f"Enumeration evaluation: {t1:.2f} s on 1 worker, {t2:.2f} s on 2 "
        f"(speed-up {t1 / t2:.2f}); metrics {'identical' if same else 'DIFFERENT'}.",
        "",
        f"Recovering the exact front over {seeds} seeds (median (min–max)):",
        "",
        "| method | recovered | unique evaluations | pymoo n_eval | generations | "
        "s, with cache | s, pymoo alone |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, algorithm in METHODS.items():
        rows = [
            search_to_front(
                config, problem, records, front, algorithm, seed, tmp / f"{name}-{label[:6]}-{seed}"
            )
            for seed in range(1, seeds + 1)
        ]
        lines.append(
            f"| {label} | {sum(r['recovered'] for r in rows)}/{seeds} | "
            f"{median_row(rows, 'unique')} | {median_row(rows, 'n_eval')} | "
            f"{median_row(rows, 'generations')} | {median_row(rows, 'seconds_cached')}"
            f" | {median_row(rows, 'seconds_uncached')} |"
        )
    live = live_speedup(config, tmp / name)
    lines += [
        "",
        f"Live search (config `runs/{name}.toml`, seed {config.seeds[0]}, "
        f"{live['unique']} unique designs): {live['t1']:.2f} s on 1 worker, "
        f"{live['t2']:.2f} s on 2 (speed-up {live['t1'] / live['t2']:.2f}); stores "
        f"{'identical' if live['identical'] else 'DIFFERENT'}.",
        "",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="gridshell,pillow")
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args(argv)
    tune_process()  # as in a search worker
    print(f"Machine: 2 workers run pure CPU work {calibration():.2f} times as fast as 1.\n")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.problems.split(","):
            print("\n".join(bench(name, args.seeds, Path(tmp))), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
