"""The ``grammar-evo`` command line."""

from __future__ import annotations

import argparse
import sys

from grammar_evo.errors import GrammarEvoError

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def _demo(args: argparse.Namespace) -> int:
    from grammar_evo.demo import main as demo_main

    return demo_main([args.mesh] if args.mesh else [])


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="grammar-evo",
        description="Evolutionary multi-objective design of quad-mesh pattern topologies.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo", help="print a mesh's strips, singularities and strip deletions",
        description="Print a coarse mesh's strips, singularities and the effect of deleting "
        "each strip. Without MESH, a 3 x 2 grid.",
    )
    demo.add_argument("mesh", nargs="?", help="a COMPAS JSON mesh file (legacy or COMPAS 2)")
    demo.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 2 bad config or input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (GrammarEvoError, FileNotFoundError) as err:
        print(f"grammar-evo: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
