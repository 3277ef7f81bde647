"""The exhaustive baseline of a config's problem, stored like a search and tabulated.

Every genome is decoded (:func:`grammar_evo.enumeration.decode_all`), each unique design is
evaluated once (its representative is its smallest genome) and committed as it completes, and
the paper's tables are written as CSV and Markdown beside the store.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import pandas as pd

from analysis.report import markdown_table
from analysis.tables import flag_fronts, front_shares, paper_table
from grammar_evo.config import ExperimentConfig
from grammar_evo.design import as_genome
from grammar_evo.enumeration import decode_all
from grammar_evo.errors import ConfigError
from grammar_evo.executors import Executor
from grammar_evo.search.cache import Evaluations
from grammar_evo.search.progress import Progress
from grammar_evo.search.report import write_report
from grammar_evo.search.runner import open_executor
from grammar_evo.store import Store, genome_string, read_table, store_path

ENUMERATION_DIR = "enumeration"


@dataclass(frozen=True)
class EnumerationResult:
    run_dir: Path
    store: Path
    report: Path
    genomes: int
    designs: int
    valid_designs: int
    evaluator_calls: int
    front: int
    invalid: dict[str, int]
    tables: tuple[Path, ...]


def enumeration_dir(config: ExperimentConfig) -> Path:
    """Where the enumeration of ``config`` is stored: ``<output>/enumeration``."""
    return config.output / ENUMERATION_DIR


def run_enumeration(config: ExperimentConfig, *, resume: bool = False,
                    executor: Executor | None = None,
                    progress: Progress | None = None) -> EnumerationResult:
    """Enumerate the config's problem into ``<output>/enumeration``; write its tables.

    Raises
    ------
    ConfigError
        If the problem is unknown, or the directory holds a store and ``resume`` is false.
    """
    from problems import get_problem

    problem = get_problem(config.problem.name, **config.problem.params)
    run_dir = enumeration_dir(config)
    path = store_path(run_dir)
    own = executor is None
    if own:
        executor = open_executor(config)
    progress = progress or Progress()
    try:
        store = _open_store(config, problem, path, resume)
        try:
            calls, invalid = _enumerate(config, problem, store, executor, progress)
        finally:
            progress.close()
            store.close()
    finally:
        if own:
            executor.close()
    tables = write_tables(run_dir, problem.objectives)
    designs = read_table(run_dir, "designs")
    return EnumerationResult(
        run_dir=run_dir, store=path, report=write_report(run_dir),
        genomes=2**problem.space.n_genes,
        designs=len(designs), valid_designs=int(designs["valid"].sum()),
        evaluator_calls=calls,
        front=int(flag_fronts(designs, problem.objectives)["pareto"].sum()),
        invalid=dict(invalid), tables=tables)


def _open_store(config: ExperimentConfig, problem, path: Path, resume: bool) -> Store:
    info = {"name": config.name, "problem": asdict(config.problem)}
    if not (resume and path.exists()):
        return Store.create(path, kind="enumeration", problem=config.problem.name,
                            objectives=problem.objectives, seed=None, config=info,
                            executor=asdict(config.executor))
    store = Store.open(path)
    if store.run_info()["config"] != info:
        store.close()
        raise ConfigError(f"cannot resume {path}: it enumerates another problem")
    store.begin_session(info, asdict(config.executor))
    return store


def _enumerate(config, problem, store: Store, executor: Executor,
               progress: Progress) -> tuple[int, Counter]:
    """Decode, evaluate and store every design; return the evaluator calls and the invalid
    genomes by reason."""
    found = decode_all(problem.space, executor)
    reps = found.representatives()
    n = problem.space.n_genes
    progress.start(f"{config.name} enumeration", None, len(reps))

    def on_record(record, _generation) -> None:
        store.add_record(record, 0)
        progress.evaluated()

    evaluations = Evaluations(problem, executor, store.records(), on_record)
    evaluations.evaluate_keys([(k, as_genome(i, n)) for k, i in reps], 0)
    store.add_genomes((genome_string(as_genome(i, n)), evaluations.cache[k].design, k, None, 0)
                      for k, genomes in found.genomes.items() for i in genomes)
    invalid = Counter(found.invalid)
    for k, genomes in found.genomes.items():
        if not evaluations.cache[k].valid:
            invalid[evaluations.cache[k].reason] += len(genomes)
    store.finish("completed", "every genome enumerated", generations=0, n_eval=len(reps),
                 unique_designs=len(reps), invalid=invalid)
    return evaluations.n_calls, invalid


def write_tables(run_dir: Path, objectives) -> tuple[Path, ...]:
    """Write the paper table and the front shares of a store as CSV and Markdown."""
    designs = read_table(run_dir, "designs")
    flagged = flag_fronts(designs, list(objectives))
    out = []
    try:
        table = paper_table(flagged, list(objectives))
    except ValueError as err:  # a metric without a positive maximum cannot be normalised
        table = pd.DataFrame({"note": [f"no normalised table: {err}"]})
    shares = pd.DataFrame([front_shares(flagged)])
    for name, df, index in (("paper_table", table, True), ("front_shares", shares, False)):
        csv, md = run_dir / f"{name}.csv", run_dir / f"{name}.md"
        df.to_csv(csv, index=index)
        md.write_text(markdown_table(df) + "\n")
        out += [csv, md]
    return tuple(out)
