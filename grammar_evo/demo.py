"""Topology demo: a mesh's strips, singularities and the effect of each strip deletion.

Run ``python -m grammar_evo.demo [MESH.json]`` or ``grammar-evo demo [MESH.json]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import is_density_deletion
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.primitives import grid
from grammar_evo.mesh.quadmesh import QuadMesh


def describe(mesh: QuadMesh) -> list[str]:
    """Return the demo report of ``mesh`` as lines of text."""
    lines = [
        f"{mesh}: {mesh.n_strips} strips, Euler characteristic {mesh.euler_characteristic}, "
        f"genus {mesh.genus}",
        "",
        "strips:",
    ]
    for i, s in enumerate(mesh.strips):
        shape = "closed" if s.closed else f"open, ends {s.ends[0]}–{s.ends[1]}"
        extra = ", self-crossing" if s.is_self_crossing else ""
        lines.append(f"  {i:3d}: {len(s.faces)} faces, {shape}{extra}")
    lines += ["", "singularities (vertex: valence, where):"]
    for v in mesh.singularities:
        where = "boundary" if v in mesh.boundary_vertices else "interior"
        pole = ", pole" if v in mesh.poles else ""
        lines.append(f"  {v:3d}: valence {mesh.valence(v)}, {where}{pole}")
    lines += ["", "strip deletions:"]
    for i in range(mesh.n_strips):
        d = delete_strips(mesh, [i])
        if not d.valid:
            lines.append(f"  {i:3d}: invalid ({d.reason})")
            continue
        notes = []
        if d.collateral:
            notes.append(f"collateral {sorted(d.collateral)}")
        if d.boundaries_changed:
            notes.append("boundaries change")
        if d.euler_changed:
            notes.append("Euler characteristic changes")
        if is_density_deletion(mesh, d):
            notes.append("density only")
        lines.append(
            f"  {i:3d}: -> {d.mesh.n_faces} faces, {d.mesh.n_strips} strips, "
            f"{len(d.mesh.singularities)} singularities"
            + (f"; {'; '.join(notes)}" if notes else "")
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    """Print the demo for the mesh file given, or for a 3 × 2 grid."""
    args = sys.argv[1:] if argv is None else argv
    mesh = read_compas_json(Path(args[0])) if args else grid(3, 2)
    print("\n".join(describe(mesh)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
