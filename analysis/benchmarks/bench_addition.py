"""Benchmark of the strip addition rule and polyedge tracking on the shared COMPAS meshes.

Prints the median time of ``add_strip`` (boundary-to-boundary, closed interior loop, ring along
the outer boundary, pole end), ``update_polyedge`` (over an addition and over a deletion) and
``add_strips`` (three polyedges), with the ratio to the target ``add_strip`` ≤ 1 ms on the
coarse mesh. Inputs are meshes as a previous rule returns them (topology cached, as after
construction). Run: ``python -m analysis.benchmarks.bench_addition``.
"""

from __future__ import annotations

import sys

from analysis.benchmarks.common import EXAMPLES, median_seconds, report
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.tracking import add_strips, update_polyedge
from grammar_evo.mesh.io import read_compas_json

TARGET = 1e-3


def bench_coarse() -> list[str]:
    mesh = read_compas_json(EXAMPLES / "coarse_quad_mesh_british_museum.json")
    across = mesh.strips[5].sides[0]  # a side of a strip: outer boundary to inner boundary
    loop = (*mesh.strips[0].sides[0], mesh.strips[0].sides[0][0])  # the closed interior loop
    ring = (*mesh.boundaries[0], mesh.boundaries[0][0])  # the whole outer boundary
    to_pole = across[:2]  # from the outer boundary to an interior vertex
    added = add_strip(mesh, across)
    crossing = mesh.strips[7].sides[0]
    deletion = delete_strips(mesh, [5])
    lines = [f"coarse_quad_mesh_british_museum: {mesh}, {mesh.n_strips} strips"]
    cases = {
        f"add_strip boundary to boundary {across}": (lambda: add_strip(mesh, across), TARGET),
        f"add_strip closed interior loop ({len(loop) - 1} edges)": (
            lambda: add_strip(mesh, loop),
            TARGET,
        ),
        f"add_strip ring along the outer boundary ({len(ring) - 1} edges)": (
            lambda: add_strip(mesh, ring),
            TARGET,
        ),
        f"add_strip to a pole {to_pole}": (lambda: add_strip(mesh, to_pole), TARGET),
        "update_polyedge over that addition (crossing it)": (
            lambda: update_polyedge(crossing, added),
            None,
        ),
        "update_polyedge over a deletion": (lambda: update_polyedge(crossing, deletion), None),
        "add_strips of three polyedges": (lambda: add_strips(mesh, [across, loop, crossing]), None),
    }
    for label, (fn, target) in cases.items():
        lines.append(report("  " + label, median_seconds(fn, 300), target))
    return lines


def bench_dense() -> list[str]:
    mesh = read_compas_json(EXAMPLES / "dense_quad_mesh_british_museum.json")
    longest = max(mesh.strips, key=lambda s: len(s.faces))
    side = longest.sides[0]
    path = (*side, side[0]) if longest.closed else side
    added = add_strip(mesh, path)
    lines = [f"dense_quad_mesh_british_museum: {mesh}, {mesh.n_strips} strips"]
    cases = {
        f"add_strip along the side of the longest strip ({len(path) - 1} edges)": (
            lambda: add_strip(mesh, path)
        ),
        "update_polyedge of that polyedge over its own addition": (
            lambda: update_polyedge(path, added)
        ),
    }
    for label, fn in cases.items():
        lines.append(report("  " + label, median_seconds(fn, 30)))
    return lines


def main() -> int:
    if not EXAMPLES.is_dir():
        print(f"the shared COMPAS examples are absent ({EXAMPLES}): nothing to measure")
        return 1
    print("\n".join(bench_coarse() + bench_dense()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
