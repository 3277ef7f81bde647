"""``grammar-evo problem``: what a config's design space holds, before any run."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "problem",
        help="genes, groups, strips and size of a config's design space",
        description="Build the config's problem and print its genes (strip groups), its "
        "supermesh, the size of its space, an estimate of its valid and unique designs from "
        "decoding random genomes (every genome when the space is small), and whether it is "
        "small enough to enumerate outright. Writes a drawing of the supermesh with its "
        "groups coloured (SVG). Exit codes: 0 ok, 2 bad config or input.",
    )
    p.add_argument("config", help="a TOML experiment config")
    p.add_argument(
        "--samples",
        type=int,
        default=200,
        help="random genomes decoded for the estimate (default 200)",
    )
    p.add_argument(
        "--drawing",
        metavar="FILE",
        help="where to write the SVG drawing (default: <config stem>_supermesh.svg "
        "in the working directory)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from grammar_evo.config import load_config
    from grammar_evo.errors import ConfigError
    from grammar_evo.spec.build import problem_of
    from grammar_evo.spec.summary import describe, summarise, supermesh_svg

    if args.samples < 1:
        raise ConfigError(f"--samples must be at least 1, got {args.samples}")
    config = load_config(args.config)
    problem = problem_of(config.problem)
    for line in describe(problem, summarise(problem, args.samples)):
        print(line)
    drawing = Path(args.drawing or f"{Path(args.config).stem}_supermesh.svg")
    drawing.write_text(
        supermesh_svg(problem.space.supermesh, problem.space.groups), encoding="utf-8"
    )
    print(f"  drawing: {drawing}")
    return 0
