"""Benchmark of the topology core on the shared COMPAS meshes.

Prints the median time of strips, ``delete_strips``, ``canonical_key`` and ``is_isomorphic``
on the coarse and dense British Museum meshes, with the ratio to the targets:
``canonical_key`` ≤ 0.3 ms (coarse), ≤ 5 ms (dense); ``delete_strips`` ≤ 0.5 ms (coarse);
then ``add_strip`` and ``update_polyedge`` (``bench_addition``): one addition ≤ 1 ms (coarse).
Run: ``python -m analysis.benchmarks.bench_topology``.
"""

from __future__ import annotations

import sys

from analysis.benchmarks.bench_addition import bench_coarse, bench_dense
from analysis.benchmarks.common import EXAMPLES, median_seconds, report
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic
from grammar_evo.mesh.quadmesh import QuadMesh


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


def main() -> int:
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
