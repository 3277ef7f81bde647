"""The ``grammar-evo`` command line (the commands of problems defined by data, ``union``,
``problem`` and ``export``, each in a module of this package)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
from pathlib import Path

from grammar_evo.cli import export, problem, union
from grammar_evo.errors import ConfigError, GrammarEvoError
from grammar_evo.runtime import keep_freed_memory, single_blas_thread

EXIT_OK, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 2, 130
EXIT_BROKEN_PIPE = 141  # what a shell reports for a program ended by SIGPIPE


def _demo(args: argparse.Namespace) -> int:
    from grammar_evo.demo import main as demo_main

    return demo_main([args.mesh] if args.mesh else [])


def _config(args: argparse.Namespace):
    """The config file with the command line's overrides applied."""
    from grammar_evo.config import ExecutorConfig, check_seed, check_workers, load_config
    from grammar_evo.memory import check_memory

    config = load_config(args.config)
    changes: dict = {}
    if getattr(args, "seed", None) is not None:
        check_seed(args.seed, "--seed")
        if len(config.seeds) > 1 and args.seed not in config.seeds:
            raise ConfigError(
                f"--seed {args.seed} is not one of the config's seeds {list(config.seeds)}"
            )
        changes.update(seeds=(args.seed,), seed_dirs=len(config.seeds) > 1)
    if args.output is not None:
        changes["output"] = Path(args.output).resolve()
    executor = config.executor
    check_workers(args.workers, "--workers")
    if args.scheduler is not None:
        # a Dask config's timeouts still hold
        executor = dataclasses.replace(
            executor, kind="dask", workers=None, scheduler=args.scheduler
        )
    elif args.executor is not None or args.workers is not None:
        kind = args.executor or executor.kind
        if args.workers is not None and kind != "process":
            raise ConfigError(f"--workers applies only to the process executor, not {kind!r}")
        workers = (
            args.workers
            if args.workers is not None
            else (executor.workers if kind == executor.kind else None)
        )
        scheduler = executor.scheduler if kind == executor.kind else None
        executor = ExecutorConfig(kind, workers, scheduler)
    config = dataclasses.replace(config, executor=executor, **changes)
    check_memory(config)
    return config


def _progress(args: argparse.Namespace):
    from grammar_evo.search.progress import make_progress

    return make_progress(args.quiet)


def _run(args: argparse.Namespace) -> int:
    from analysis.run_report import write_run_report
    from grammar_evo.search.runner import run_experiment

    config = _config(args)
    for r in run_experiment(config, resume=args.resume, progress=_progress(args)):
        report = write_run_report(r.run_dir)
        print(
            f"{config.name} (problem {config.problem.name}, seed {r.seed}): {r.status}, "
            f"{r.stop_reason}"
        )
        reused = f", {r.reused} reused from the store" if r.resumed else ""
        print(
            f"  unique designs evaluated: {r.unique_designs} ({r.valid_designs} valid; "
            f"{r.evaluator_calls} evaluated in this session{reused}; pymoo n_eval "
            f"{r.n_eval}) in {r.generations} generations"
        )
        print(f"  front: {len(r.front)} designs")
        print(f"  store:  {_shown(r.store)}")
        print(f"  report: {_shown(report)}")
    return EXIT_OK


def _enumerate(args: argparse.Namespace) -> int:
    from analysis.run_report import write_run_report, write_tables
    from grammar_evo.search.enumeration import run_enumeration

    config = _config(args)
    r = run_enumeration(
        config, resume=args.resume, progress=_progress(args), allow_large=args.allow_large
    )
    tables = write_tables(r.run_dir)
    report = write_run_report(r.run_dir)
    print(
        f"{config.name} (problem {config.problem.name}): enumerated {r.genomes} genomes, "
        f"{r.designs} unique designs ({r.valid_designs} valid), front: {r.front} designs"
    )
    print(
        f"  invalid genomes: {sum(r.invalid.values())}"
        + "".join(f"\n    {n:6d}  {reason}" for reason, n in sorted(r.invalid.items()))
    )
    print(f"  store:  {_shown(r.store)}")
    print(f"  report: {_shown(report)}")
    print(f"  tables: {', '.join(_shown(p) for p in tables)}")
    return EXIT_OK


def _compare(args: argparse.Namespace) -> int:
    from analysis.compare import run_comparison
    from analysis.comparison_tables import format_comparison

    config = _config(args)
    if args.seeds is not None and args.seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {args.seeds}")
    seeds = None if args.seeds is None else range(1, args.seeds + 1)
    r = run_comparison(config, seeds, resume=args.resume, progress=_progress(args))
    print(
        f"{config.name} (problem {config.problem.name}): {len(r.seeds)} seeds, "
        f"{r.enumeration.designs} designs enumerated, budget {r.budget} unique evaluations"
    )
    used: dict[str, list[int]] = {}
    for (method, _), run in r.runs.items():
        used.setdefault(method, []).append(run.unique_designs)
    used["enumeration"] = [r.enumeration.designs]
    for row in format_comparison(r.table).itertuples():
        print(
            f"  {row.method}: recall {row.recall}, hv_ratio {row.hv_ratio}, full recall in "
            f"{row.full_recall} of {row.runs} runs, unique evaluations to full recall "
            f"{row.evals_to_recall}; unique evaluations used: median "
            f"{statistics.median(used[row.method]):g}"
        )
    print(f"  report: {_shown(r.report.markdown)}, {_shown(r.report.html)}")
    return EXIT_OK


def _report(args: argparse.Namespace) -> int:
    from analysis.run_report import write_run_report
    from grammar_evo.search.store import STORE_NAME

    run_dir = Path(args.run_dir)
    # a multi-seed output directory holds one run directory per seed
    dirs = (
        [run_dir]
        if (run_dir / STORE_NAME).is_file() or not run_dir.is_dir()
        else sorted(p.parent for p in run_dir.glob(f"*/{STORE_NAME}")) or [run_dir]
    )
    for d in dirs:
        print(f"report: {_shown(write_run_report(d, all_designs=args.all_designs))}")
    return EXIT_OK


def _shown(path: Path | None) -> str:
    """A path relative to the working directory where it is inside it."""
    if path is None:
        return "-"
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _executor_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", help="a TOML experiment config (see runs/*.toml)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the run stored in the output directory (reusing its "
        "evaluations) instead of refusing to overwrite it",
    )
    p.add_argument(
        "--executor",
        choices=("serial", "process", "dask"),
        help="where evaluations run (default: the config's, else local processes)",
    )
    p.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run evaluations on a Dask cluster, e.g. tcp://host:8786",
    )
    p.add_argument(
        "--output",
        metavar="DIR",
        help="output directory, relative to the working directory (overrides the "
        "config's, which is relative to the config file)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="grammar-evo",
        description="Evolutionary multi-objective design of quad-mesh pattern topologies.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo",
        help="print a mesh's strips, singularities and strip deletions",
        description="Print a coarse mesh's strips, singularities and the effect of deleting "
        "each strip. Without MESH, a 3 x 2 grid.",
    )
    demo.add_argument("mesh", nargs="?", help="a COMPAS JSON mesh file (legacy or COMPAS 2)")
    demo.set_defaults(func=_demo)
    run = sub.add_parser(
        "run",
        help="search a problem's design space (pymoo), storing every step",
        description="Search the design space of the config's problem with its algorithm, "
        "seed by seed. Each run directory gets a SQLite store (every evaluation committed as "
        "it completes) and a report. A killed run continues with --resume and ends as an "
        "uninterrupted one would. Exit codes: 0 ok, 2 bad config or input.",
    )
    _executor_options(run)
    run.add_argument("--seed", type=int, help="run only this seed")
    run.set_defaults(func=_run)
    enum = sub.add_parser(
        "enumerate",
        help="evaluate every design of the config's problem (the baseline)",
        description="Decode every genome of the config's problem and evaluate each unique "
        "design once, into <output>/enumeration: the store, a report and the paper's tables "
        "(CSV and Markdown). Exit codes: 0 ok, 2 bad config or input.",
    )
    _executor_options(enum)
    enum.add_argument(
        "--allow-large",
        action="store_true",
        help="enumerate even past 2^24 genomes (refused otherwise: at about a "
        "millisecond a genome, 2^24 take hours)",
    )
    enum.set_defaults(func=_enumerate)
    compare = sub.add_parser(
        "compare",
        help="compare the search over seeds with random search and the enumeration",
        description="Enumerate the config's problem (reusing <output>/enumeration), run its "
        "algorithm on every seed and random search with the same budget of unique "
        "evaluations (the algorithm's median, at most the config's unique_evaluations), "
        "into <output>/comparison/<method>/seed-N, and write the comparison report there: "
        "median and interquartile range of each indicator against the exact front, anytime "
        "curves, fronts, design gallery and similarity map (Markdown, self-contained HTML, "
        "CSV, PNG and SVG). Exit codes: 0 ok, 2 bad config or input.",
    )
    _executor_options(compare)
    compare.add_argument(
        "--seeds",
        type=int,
        metavar="N",
        help="run seeds 1..N (default: the config's seeds if it lists several, else 10)",
    )
    compare.set_defaults(func=_compare)
    report = sub.add_parser(
        "report",
        help="write the Markdown/HTML/CSV report of a run directory",
        description="Write report.md, a self-contained report.html, the tables as CSV "
        "(designs.csv, front.csv, generations.csv...) and the figures into RUN_DIR from its "
        "store, with indicators against the exact front when an enumeration of the same "
        "problem is stored beside it. Exit codes: 0 ok, 2 bad input.",
    )
    report.add_argument(
        "run_dir",
        help="a run directory (holding results.sqlite), or an "
        "output directory of several seeds' run directories",
    )
    report.add_argument(
        "--all-designs",
        action="store_true",
        help="picture every design, each evaluated again (default: the Pareto designs)",
    )
    report.set_defaults(func=_report)
    for command in (union, problem, export):
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 2 bad config or input, 130
    interrupted, 141 output closed by its reader, as by ``grammar-evo demo | head -1``)."""
    keep_freed_memory()
    parser = build_parser()
    args = parser.parse_args(argv)
    single_blas_thread()
    try:
        code = args.func(args)
        # the last buffered output meets a closed pipe here, not at exit
        sys.stdout.flush()
        return code
    except (GrammarEvoError, FileNotFoundError) as err:
        print(f"grammar-evo: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("grammar-evo: interrupted; continue with --resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader has gone: what is still buffered would fail again at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
