"""``grammar-evo union``: the submeshes and supermeshes of a few meshes, with provenance."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "union",
        help="the union supermeshes of a few quad meshes, and why there are none",
        description="Compute the common submeshes and the union supermeshes of the input "
        "meshes (COMPAS JSON or OBJ) by the similarity algebra. Prints each supermesh's "
        "strips and where they come from (common, or the input and its strip); with -o, "
        "writes them as COMPAS JSON (union.json lists them with their provenance). When "
        "there is no supermesh, says why. Exit codes: 0 ok (also when there is no union), "
        "2 bad input.",
    )
    p.add_argument("meshes", nargs="+", help="two or more COMPAS JSON or OBJ mesh files")
    p.add_argument("-o", "--output", metavar="DIR", help="write the meshes into DIR")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from grammar_evo.errors import ConfigError
    from grammar_evo.mesh.io import write_compas_json
    from grammar_evo.spec.meshes import read_mesh
    from grammar_evo.spec.unions import isomorphic_pairs, unite, why_no_union

    if len(args.meshes) < 2:
        raise ConfigError("union needs at least two meshes")
    meshes = [read_mesh(path, path) for path in args.meshes]
    counts = {m.n_boundaries for m in meshes}
    if len(counts) > 1:
        raise ConfigError(
            f"the meshes have different numbers of boundaries "
            f"({[m.n_boundaries for m in meshes]}): no union keeps them all"
        )
    for i, (path, m) in enumerate(zip(args.meshes, meshes, strict=True)):
        print(
            f"input {i}: {path}: {m.n_faces} faces, {m.n_strips} strips, "
            f"{len(m.singularities)} singular vertices"
        )
    for note in isomorphic_pairs(meshes):
        print(f"note: {note}")
    result = unite(meshes)
    print(
        f"{len(result.submeshes)} common submeshes, {len(result.supermeshes)} supermeshes "
        f"({result.n_combinations} combinations tried, {result.n_failed} failed)"
    )
    listing: dict = {
        "inputs": [str(Path(p).resolve()) for p in args.meshes],
        "submeshes": [],
        "supermeshes": [],
    }
    out = Path(args.output) if args.output else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    for k, sub in enumerate(result.submeshes):
        deleted = [sorted(rec.strips) for rec in (recs[0] for recs in sub.records)]
        print(
            f"  submesh {k}: {sub.mesh.n_faces} faces, {sub.mesh.n_strips} strips; "
            + "; ".join(f"input {i} deletes strips {d}" for i, d in enumerate(deleted))
        )
        entry = {
            "faces": sub.mesh.n_faces,
            "strips": sub.mesh.n_strips,
            "deleted_per_input": deleted,
        }
        if out is not None:
            entry["file"] = write_compas_json(
                sub.mesh, out / f"submesh_{k}.json", f"submesh {k}"
            ).name
        listing["submeshes"].append(entry)
    for k, sm in enumerate(result.supermeshes):
        per_input = {i: sm.strips_of(i) for i in range(len(meshes))}
        common = [s for s, p in enumerate(sm.provenance) if p is None]
        print(
            f"  supermesh {k}: {sm.mesh.n_faces} faces, {sm.mesh.n_strips} strips; common "
            f"{common}; " + "; ".join(f"from input {i}: {list(s)}" for i, s in per_input.items())
        )
        entry = {
            "faces": sm.mesh.n_faces,
            "strips": sm.mesh.n_strips,
            "submesh": result.submeshes.index(sm.submesh),
            "provenance": ["common" if p is None else p for p in sm.provenance],
            "sources": [None if s is None else list(s) for s in sm.sources],
            "strips_per_input": {str(i): list(s) for i, s in per_input.items()},
        }
        if out is not None:
            entry["file"] = write_compas_json(
                sm.mesh, out / f"supermesh_{k}.json", f"supermesh {k}"
            ).name
        listing["supermeshes"].append(entry)
    if not result.supermeshes:
        reasons = why_no_union(meshes, result)
        listing["why_none"] = reasons
        print("no supermesh:")
        for reason in reasons:
            print(f"  {reason}")
    if out is not None:
        (out / "union.json").write_text(json.dumps(listing, indent=1), encoding="utf-8")
        print(f"written: {out}")
    return 0
