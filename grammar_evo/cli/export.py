"""``grammar-evo export``: a design of a run as COMPAS JSON or OBJ, in 3D, with its metrics."""

from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser(
        "export",
        help="write a design's coarse and dense meshes (3D) for Rhino or COMPAS",
        description="Rebuild the run's problem from its store, decode the design and evaluate "
        "it again (checked against the stored metrics), and write its coarse and dense "
        "meshes with their final 3D geometry (form found and planarised for the gridshell, "
        "lifted for the pillow) and its metrics as attributes (COMPAS JSON) or comments "
        "(OBJ). Exit codes: 0 ok, 2 bad input.",
    )
    p.add_argument("run_dir", metavar="RUN", help="a run directory (holding results.sqlite)")
    p.add_argument(
        "design", metavar="DESIGN", help="a design id (see the report), or its genome of 0s and 1s"
    )
    p.add_argument("--format", choices=("compas", "obj"), default="compas")
    p.add_argument("-o", "--output", metavar="DIR", help="output directory (default RUN/export)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from grammar_evo.search.export import export_design

    for path in export_design(args.run_dir, args.design, args.format, args.output):
        print(f"written: {path}")
    return 0
