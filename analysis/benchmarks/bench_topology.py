"""Benchmark of the topology core on the shared COMPAS meshes.

Prints the median time of strips, ``delete_strips``, ``canonical_key`` and ``is_isomorphic``
on the coarse and dense British Museum meshes, with the ratio to the targets:
``canonical_key`` ≤ 0.3 ms (coarse), ≤ 5 ms (dense); ``delete_strips`` ≤ 0.5 ms (coarse);
then ``add_strip`` and ``update_polyedge`` (``bench_addition``): one addition ≤ 1 ms (coarse).
First, ``reduce_density`` on 100 × 100 and 300 × 300 grids (wall and CPU medians; targets
≤ 2 s and ≤ 10 s; before the working mesh of issue #13 they took 31 s and over 300 s); these
need no shared data. Run: ``python -m analysis.benchmarks.bench_topology [--density-only]``.
"""

from __future__ import annotations

import statistics
import sys
import time

from analysis.benchmarks.bench_addition import bench_coarse, bench_dense
from analysis.benchmarks.common import EXAMPLES, median_seconds, report
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic
from grammar_evo.mesh.primitives import grid
from grammar_evo.mesh.quadmesh import QuadMesh

# grid size -> (runs, target seconds) of reduce_density
DENSITY_GRIDS = {100: (3, 2.0), 300: (1, 10.0)}


def fresh(mesh: QuadMesh) -> QuadMesh:
    """A copy with no cached topology, so timings include the derived structures."""
    return QuadMesh(mesh.vertices, mesh.faces)


def bench_mesh(name: str, targets: dict[str, float]) -> list[str]:
    mesh = read_compas_json(EXAMPLES / f"{name}.json")
    other = fresh(mesh)
    strip = max(range(mesh.n_strips), key=lambda s: len(mesh.strips[s].faces))
    lines = [f"{name}: {mesh}, {mesh.n_strips} strips"]
    cases = {
        "construct + validate": lambda: fresh(mesh),
        "strips (from scratch)": lambda: fresh(mesh).strips,
        "delete_strips (longest strip)": lambda: delete_strips(mesh, [strip]),
        "canonical_key": lambda: canonical_key(mesh),
        "canonical_key (fresh mesh, edges included)": lambda: canonical_key(fresh(mesh)),
        "is_isomorphic (VF2, isomorphic pair)": lambda: is_isomorphic(mesh, other),
    }
    repeats = 200 if mesh.n_faces < 100 else 30
    for label, fn in cases.items():
        lines.append(report("  " + label, median_seconds(fn, repeats), targets.get(label)))
    return lines


def bench_density() -> list[str]:
    """Median wall and CPU seconds of ``reduce_density`` on fresh n × n grids (the grid is
    built outside the timing; its strips are found inside), each checked to reduce to one
    quad, with the ratio of the CPU median to the target."""
    lines = ["reduce_density on n × n grids (a busy machine inflates wall time, less CPU):"]
    for n, (runs, target) in DENSITY_GRIDS.items():
        wall, cpu = [], []
        for _ in range(runs):
            mesh = grid(n, n)
            w, c = time.perf_counter(), time.process_time()
            reduced = reduce_density(mesh)
            wall.append(time.perf_counter() - w)
            cpu.append(time.process_time() - c)
            assert reduced.n_faces == 1, reduced
        label = f"  {n} × {n}, {runs} run(s), CPU (wall {statistics.median(wall):.2f} s)"
        lines.append(report(label, statistics.median(cpu), target))
    return lines


def main() -> int:
    print("\n".join(bench_density()))
    if "--density-only" in sys.argv[1:]:
        return 0
    if not EXAMPLES.is_dir():
        print(f"the shared COMPAS examples are absent ({EXAMPLES}): nothing to measure")
        return 1
    lines = bench_mesh(
        "coarse_quad_mesh_british_museum",
        {"canonical_key": 0.3e-3, "delete_strips (longest strip)": 0.5e-3},
    )
    lines += bench_mesh("coarse_quad_mesh_british_museum_poles", {})
    lines += bench_mesh("dense_quad_mesh_british_museum", {"canonical_key": 5e-3})
    # the addition rule and polyedge tracking (target: one addition ≤ 1 ms on the coarse mesh)
    lines += ["", "strip addition and polyedge tracking:", *bench_coarse(), *bench_dense()]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
