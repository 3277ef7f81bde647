"""Do the metrics measure the designs, not the solvers? (Not a timed test.)

For the two paper problems and a scalable member of each (``scale`` and ``scale_gridshell``,
both g = 12), decodes the genomes (all of them, or a random sample of ``--genomes``), groups
them by design key, and evaluates the design of each of up to ``--pairs`` genomes per key. It
prints:

* the spread of each metric within a design: the largest relative difference
  ``|a - b| / max(|a|, |b|)`` between genomes of one key, separately for the genomes whose
  decoded meshes are identical up to vertex numbering (the same coarse positions: only the
  solvers can tell them apart; target at most 1e-6) and for all genomes of a key (their
  coarse positions may differ: the placement, not the solvers, sets that spread);
* the designs' order by every metric against a solver ten times tighter (relaxation and
  planarisation tolerances, second-order tolerance): Kendall's tau, the swapped pairs and the
  largest relative change (absolute for the warp ``W``, rounding-level once converged);
* how many designs leave planarisation warp above its tolerance (the gridshell's ``W``) and
  how many relaxations hit their iteration cap (invalid with a stable reason).

Run with ``python -m analysis.benchmarks.bench_convergence [--genomes 256] [--pairs 3]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import random
from collections import defaultdict

import numpy as np
from scipy.stats import kendalltau

from analysis.benchmarks.common import tune_process
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import as_genome, decode
from grammar_evo.mesh.quadmesh import QuadMesh

PROBLEMS = (
    ("gridshell", {}),
    ("pillow", {}),
    ("scale", {"g": 12}),
    ("scale_gridshell", {"g": 12}),
)


TIE = 1e-6
"""Relative difference below which two designs' metric values count as tied."""
ABSOLUTE = {"W": 1e-9}
"""Metrics compared by their absolute change, with the difference (m) below which two designs
tie: the warp left is rounding (1e-12 m) once converged."""


def tighter(evaluator, factor: float = 10.0):
    """The same evaluator with every solver tolerance divided by ``factor``."""
    cfg = evaluator.config
    changes = {
        "relax": dataclasses.replace(
            cfg.relax, tolerance=cfg.relax.tolerance / factor, iterations=cfg.relax.iterations * 2
        )
    }
    if hasattr(cfg, "planarise"):
        changes["planarise"] = dataclasses.replace(
            cfg.planarise,
            step_tolerance=cfg.planarise.step_tolerance / factor,
            iterations=cfg.planarise.iterations * 2,
        )
    if hasattr(cfg, "analysis_tol"):
        changes["analysis_tol"] = cfg.analysis_tol / factor
        changes["analysis_max_iter"] = cfg.analysis_max_iter * 2
    return type(evaluator)(dataclasses.replace(cfg, **changes))


def settles(evaluation, evaluator) -> bool:
    """Whether the evaluation's planarisation (if any) met its tolerances before its cap."""
    cap = getattr(getattr(evaluator.config, "planarise", None), "iterations", None)
    done = evaluation.info.get("planarise_iterations")
    return done is None or (done < cap and evaluation.info.get("planarise_converged", True))


def placement(mesh: QuadMesh) -> np.ndarray:
    """The coarse vertex positions, sorted: equal for meshes equal up to numbering."""
    xyz = np.round(mesh.vertices, 9)
    return xyz[np.lexsort(xyz.T[::-1])]


def spread(values: list[float], absolute: bool = False) -> float:
    """Largest difference of ``values``, relative to the largest magnitude unless
    ``absolute``."""
    top = 1.0 if absolute else max(abs(v) for v in values)
    return (max(values) - min(values)) / top if top > 0 else 0.0


def swaps(
    a: np.ndarray, b: np.ndarray, tie: float = 0.0, absolute: bool = False
) -> list[tuple[int, int]]:
    """Pairs of designs (indices) ordered one way by ``a`` and the other by ``b``, leaving
    out pairs whose ``b`` values are within ``tie`` of each other (relative unless
    ``absolute``)."""
    n = len(a)
    return [
        (i, j)
        for i in range(n)
        for j in range(i + 1, n)
        if (a[i] - a[j]) * (b[i] - b[j]) < 0
        and abs(b[i] - b[j]) > tie * (1.0 if absolute else max(abs(b[i]), abs(b[j])))
    ]


def study(name: str, params: dict, n_genomes: int, n_pairs: int, seed: int) -> None:
    problem = get_problem(name, **params)
    space, evaluator = problem.space, problem.evaluator
    total = 2**space.n_genes
    indices = list(range(total))
    if total > n_genomes:
        indices = sorted(random.Random(seed).sample(indices, n_genomes))
    by_key: dict[bytes, list] = defaultdict(list)
    for i in indices:
        design = decode(space, as_genome(i, space.n_genes))
        if design.valid and len(by_key[design.key]) < n_pairs:
            by_key[design.key].append(design)
    metrics = evaluator.metric_names
    print(
        f"\n{problem.name}: {len(indices)} of {total} genomes, {len(by_key)} designs, "
        f"metrics {', '.join(metrics)}"
    )
    same: dict[str, float] = dict.fromkeys(metrics, 0.0)
    every: dict[str, float] = dict.fromkeys(metrics, 0.0)
    n_same = n_all = 0
    reps, invalid, warped = [], defaultdict(int), 0
    for designs in by_key.values():
        evaluations = [evaluator.evaluate(d.mesh) for d in designs]
        for e in evaluations:
            if not e.valid:
                invalid[e.reason] += 1
        good = [(d, e) for d, e in zip(designs, evaluations, strict=True) if e.valid]
        if not good:
            continue
        reps.append(good[0])
        if "W" in good[0][1].metrics and not good[0][1].info.get("planarise_converged", True):
            warped += 1
        if len(good) < 2:
            continue
        n_all += 1
        first = placement(good[0][0].mesh)
        identical = [
            e
            for d, e in good
            if placement(d.mesh).shape == first.shape
            and np.allclose(placement(d.mesh), first, atol=1e-9)
        ]
        for m in metrics:
            absolute = m in ABSOLUTE
            every[m] = max(every[m], spread([e.metrics[m] for _, e in good], absolute))
            if len(identical) >= 2:
                same[m] = max(same[m], spread([e.metrics[m] for e in identical], absolute))
        n_same += len(identical) >= 2
    print(f"  invalid evaluations: {dict(invalid) or 'none'}")
    if "W" in metrics:
        print(
            f"  designs with warp left above the planarisation tolerance: {warped} of {len(reps)}"
        )
    print(
        f"  largest spread within a design, {n_same} designs with identical placements: "
        + ", ".join(f"{m} {same[m]:.1e}" for m in metrics)
    )
    print(
        f"  largest spread within a design, {n_all} designs with several genomes: "
        + ", ".join(f"{m} {every[m]:.1e}" for m in metrics)
    )
    tight = tighter(evaluator)
    tight_evals = [tight.evaluate(d.mesh) for d, _ in reps]
    keep = [k for k, e in enumerate(tight_evals) if e.valid]
    # a design whose planarisation stops at its iteration cap changes with the budget
    settled = [k for k in keep if settles(reps[k][1], evaluator) and settles(tight_evals[k], tight)]
    if "W" in metrics:
        print(
            "  designs whose planarisation stopped at its iteration cap: "
            f"{len(keep) - len(settled)}"
        )
    note = "" if len(settled) == len(keep) else f" over the {len(settled)} settled designs"
    for m in metrics:
        a = np.array([reps[k][1].metrics[m] for k in keep])
        b = np.array([tight_evals[k].metrics[m] for k in keep])
        tau = kendalltau(a, b).statistic if len(keep) > 1 else 1.0
        swapped = [(keep[i], keep[j]) for i, j in swaps(a, b)]  # as indices of the designs
        x = np.array([reps[k][1].metrics[m] for k in settled])
        y = np.array([tight_evals[k].metrics[m] for k in settled])
        # distinct designs can be mirror images with equal metrics: their order is noise
        tie = ABSOLUTE.get(m)
        real = [(settled[i], settled[j]) for i, j in swaps(x, y, tie or TIE, tie is not None)]
        if m in ABSOLUTE:
            # a converged warp is rounding (1e-12 m): only its absolute change means anything
            change = float(np.max(np.abs(x - y), initial=0.0))
            size = f"largest absolute change {change:.1e} {evaluator.units[m]}"
        else:
            change = float(np.max(np.abs(x - y) / np.maximum(np.abs(y), 1e-300), initial=0.0))
            size = f"largest relative change {change:.1e}"
        print(
            f"  {m}: Kendall tau against a 10x tighter solver {tau:.6f}, {size}{note}, "
            f"swaps {swapped if swapped else 'none'}, of settled pairs not tied "
            f"{real if real else 'none'}"
        )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--genomes",
        type=int,
        default=256,
        help="genomes decoded per problem (a random sample beyond that)",
    )
    parser.add_argument("--pairs", type=int, default=3, help="genomes evaluated per design")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--only", choices=[p for p, _ in PROBLEMS], default=None)
    args = parser.parse_args(argv)
    tune_process()
    for name, params in PROBLEMS:
        if args.only in (None, name):
            study(name, params, args.genomes, args.pairs, args.seed)


if __name__ == "__main__":
    main()
