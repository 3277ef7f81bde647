"""Timing of whole evaluations at 500 faces, with a per-stage breakdown.

For a handful of coarse designs — the paper's gridshell supermesh and its one-quad start on
the ellipse, a grid and a pole disc; the pillow's input designs A (centre pole) and B (corner
poles), a grid and a pole disc — prints the median wall time of each stage and of the whole
evaluation, and the ratio of the total to its target on one core (gridshell 30 ms, pillow
40 ms, both load cases in second order), corrected by a reference kernel's slowdown against
a quiet machine, for the wall time and for the CPU time (the steadier of the two on a loaded
machine). As in a search worker, BLAS is held to one thread and the allocator keeps freed
memory (:func:`grammar_evo.runtime.keep_freed_memory`; ``--default-allocator`` to compare).
The designs of an evaluator take turns, round by round.

The converged solvers (relaxation to 1e-9 × the curve length, planarisation to the nearest
planar mesh by Gauss–Newton then Newton steps) print their iteration counts per design; the
last line per evaluator names its slowest design by CPU time and its quiet-machine ratio.

Run with ``python -m analysis.benchmarks.bench_evaluators [--repeats 20]``.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time

import numpy as np
from scipy.linalg.lapack import dpbtrf

from analysis.benchmarks.common import report, tune_process
from grammar_evo.evaluators import (
    Evaluator,
    GridshellEvaluator,
    PillowEvaluator,
    pillow_config,
)
from grammar_evo.mesh.primitives import grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from problems.gridshell import gridshell_supermesh, initial_quad
from problems.pillow import pillow_inputs

TARGETS = {"gridshell": 30e-3, "pillow": 40e-3}
QUIET_KERNEL = 6.2e-3
"""Median of :func:`_reference_kernel` over 200 calls on an idle benchmark machine (2026-12)."""


def _centred(mesh: QuadMesh) -> QuadMesh:
    xy = mesh.vertices[:, :2]
    xy = xy - (xy.max(axis=0) + xy.min(axis=0)) / 2
    return mesh.with_vertices(np.column_stack([xy, np.zeros(len(xy))]))


def _disc(k: int, radius: float, turn: float) -> QuadMesh:
    mesh = pole_disc(k, radius)
    c, s = np.cos(turn), np.sin(turn)
    xy = mesh.vertices[:, :2] @ np.array([[c, s], [-s, c]])
    return mesh.with_vertices(np.column_stack([xy, np.zeros(mesh.n_vertices)]))


def designs() -> dict[str, tuple[Evaluator, dict[str, QuadMesh]]]:
    """The evaluators (paper defaults, 500 faces) and the designs each is timed on."""
    design_a, design_b = pillow_inputs()
    return {
        "gridshell": (
            GridshellEvaluator(),
            {
                "supermesh": gridshell_supermesh()[0],
                "initial quad": initial_quad(),
                "grid 3x3": _centred(grid(3, 3, (15.0, 10.0))),
                "pole disc 6": _disc(6, 4.0, 0.3),
            },
        ),
        "pillow": (
            PillowEvaluator(pillow_config(centre=(0.0, 0.0))),
            {
                "design A (centre pole)": design_a,
                "design B (corner poles)": design_b,
                "grid 2x2": _centred(grid(2, 2, (10.0, 10.0))),
                "pole disc 4": _disc(4, 4.0, np.pi / 4),
            },
        ),
    }


def _reference_kernel() -> None:
    """A fixed banded Cholesky (3000 unknowns, band 200), the core of a pillow evaluation."""
    n, band = 3000, 200
    ab = np.full((band + 1, n), -1.0 / band, order="F")
    ab[band] = 4.0
    dpbtrf(ab, lower=0, overwrite_ab=1)


def stage_medians(
    evaluator: Evaluator, meshes: dict[str, QuadMesh], repeats: int
) -> dict[str, dict[str, float]]:
    """Per design, the median wall seconds of each stage and of the total over ``repeats``
    evaluations, and the median process CPU seconds of an evaluation as ``"cpu"``.

    The designs take turns, one evaluation each per round, so that the machine's slow spells
    (these are shared 2-core machines) fall on all of them alike.
    """
    runs: dict[str, list] = {name: [] for name in meshes}
    cpu: dict[str, list[float]] = {name: [] for name in meshes}
    for mesh in meshes.values():
        evaluator.evaluate(mesh)  # warm-up
    reference, reference_cpu = [], []
    for _ in range(repeats):
        for name, mesh in meshes.items():
            start = time.process_time()
            runs[name].append(evaluator.evaluate(mesh))
            cpu[name].append(time.process_time() - start)
        start, start_cpu = time.perf_counter(), time.process_time()
        _reference_kernel()
        reference.append(time.perf_counter() - start)
        reference_cpu.append(time.process_time() - start_cpu)
    out = {}
    for name, evaluations in runs.items():
        invalid = [e.reason for e in evaluations if not e.valid]
        if invalid:
            raise SystemExit(f"benchmark design {name!r} is invalid: {invalid[0]}")
        medians = {
            stage: statistics.median(e.timings[stage] for e in evaluations)
            for stage in evaluations[0].timings
        }
        medians["cpu"] = statistics.median(cpu[name])
        out[name] = medians
    out["reference kernel"] = {
        "total": statistics.median(reference),
        "cpu": statistics.median(reference_cpu),
    }
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument(
        "--default-allocator",
        action="store_true",
        help="leave glibc's allocator as it is (search workers tune it)",
    )
    args = parser.parse_args(argv)
    tuned = tune_process(allocator=not args.default_allocator)
    print(f"allocator keeps freed memory, as in a search worker: {tuned}")
    for kind, (evaluator, meshes) in designs().items():
        print(
            f"{kind} ({', '.join(evaluator.metric_names)}), target "
            f"{TARGETS[kind] * 1e3:.0f} ms per evaluation"
        )
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        results = stage_medians(evaluator, meshes, args.repeats)
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
        print(f"  page faults per evaluation: {faults / ((args.repeats + 1) * len(meshes)):.0f}")
        reference = results.pop("reference kernel")
        kernel = reference["total"]
        slowdown = kernel / QUIET_KERNEL
        # CPU time shrugs off the other processes' turns but not their cache and memory
        # traffic: the kernel's CPU time measures that slowdown
        cpu_slowdown = reference["cpu"] / QUIET_KERNEL
        print(
            f"  reference kernel: {kernel * 1e3:.2f} ms ({QUIET_KERNEL * 1e3:.1f} ms on a quiet "
            f"machine: this run's machine was {slowdown:.2f}x as slow)"
        )
        worst = (0.0, "")
        for name, medians in results.items():
            worst = max(worst, (medians["cpu"] / cpu_slowdown / TARGETS[kind], name))
            mesh = meshes[name]
            evaluation = evaluator.evaluate(mesh)
            faces = evaluation.dense.n_faces
            print(
                report(
                    f"  {name} ({mesh.n_faces} coarse, {faces} dense faces)",
                    medians["total"],
                    TARGETS[kind],
                )
                + f"   (quiet-machine ratio {medians['total'] / slowdown / TARGETS[kind]:.2f})"
            )
            stages = "  ".join(
                f"{s} {t * 1e3:.2f}" for s, t in medians.items() if s not in ("total", "cpu")
            )
            print(
                f"      stages (ms): {stages}   | cpu time {medians['cpu'] * 1e3:.2f} (quiet-"
                f"machine ratio {medians['cpu'] / cpu_slowdown / TARGETS[kind]:.2f})"
            )
            solvers = {
                k: evaluation.info[k]
                for k in ("relax_iterations", "planarise_iterations", "analysis_iterations")
                if k in evaluation.info
            }
            print(f"      solver iterations: {solvers}")
        verdict = "meets" if worst[0] <= 1.0 else "misses"
        print(
            f"  slowest design by CPU time: {worst[1]}, quiet-machine ratio {worst[0]:.2f} "
            f"({verdict} the {TARGETS[kind] * 1e3:.0f} ms target)"
        )


if __name__ == "__main__":
    main()
