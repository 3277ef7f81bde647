"""The exhaustive baseline of a config's problem, stored like a search and tabulated.

Every genome is decoded (:func:`grammar_evo.search.decoding.decode_all`, its progress kept in
the run directory so that a resumed enumeration decodes only the genomes left), each unique
design is evaluated once (its representative is its smallest genome) and committed as it
completes, and its tables and report are written by the application (:mod:`analysis.tables`,
:mod:`analysis.run_report`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

from grammar_evo.config import ExperimentConfig
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import as_genome, genome_string
from grammar_evo.errors import ConfigError
from grammar_evo.search.cache import Evaluations
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.executors import Executor
from grammar_evo.search.progress import Progress
from grammar_evo.search.rundir import RunLock, check_output
from grammar_evo.search.runner import executor_of, record_failure
from grammar_evo.search.store import Store, read_table, store_path
from grammar_evo.search.store_files import discard_partial
from grammar_evo.spec.build import built_from, problem_of

ENUMERATION_DIR = "enumeration"
DECODED = "decoded.checkpoint"
"""The decoding so far (:class:`~grammar_evo.search.decoding.DecodeCheckpoint`), in the run
directory until the enumeration completes: a resumed enumeration decodes only the rest."""
LARGE_ENUMERATION_GENES = 24
"""Past this many genes (2^24 genomes, hours of decoding), enumerating needs ``allow_large``."""


@dataclass(frozen=True)
class EnumerationResult:
    """The outcome of an enumeration: counts of genomes, unique designs and the exact front."""

    run_dir: Path
    store: Path
    genomes: int
    designs: int
    valid_designs: int
    evaluator_calls: int
    front: int
    invalid: dict[str, int]


def enumeration_dir(config: ExperimentConfig) -> Path:
    """Where the enumeration of ``config`` is stored: ``<output>/enumeration``."""
    return config.output / ENUMERATION_DIR


def run_enumeration(
    config: ExperimentConfig,
    *,
    resume: bool = False,
    executor: Executor | None = None,
    progress: Progress | None = None,
    problem: DesignProblem | None = None,
    allow_large: bool = False,
) -> EnumerationResult:
    """Enumerate a problem into ``<output>/enumeration`` of ``config``.

    ``problem`` defaults to the registered problem the config's ``[problem]`` names.

    Raises
    ------
    ConfigError
        If the problem is unknown, it has more than 2^24 genomes and ``allow_large`` is false,
        the output is not allowed, another process uses the directory, or the directory holds
        a store and ``resume`` is false.
    StoreError
        If the stored enumeration's store is damaged or read-only.

    Like a search (:func:`~grammar_evo.search.runner.run_search`), an enumeration holds its
    directory's lock, and one that ends by an error is recorded as ``failed``.

    Examples
    --------
    >>> import tempfile
    >>> config = ge.parse_config({"problem": {"name": "toy"}, "output": tempfile.mkdtemp(),
    ...                           "executor": {"kind": "serial"}, "algorithm": {"pop_size": 4},
    ...                           "termination": {"generations": 3}})
    >>> result = ge.run_enumeration(config)  # into <output>/enumeration
    >>> result.genomes, result.designs  # 2^10 genomes, and the toy space holds 4 designs
    (1024, 4)
    """
    if problem is None:
        problem = problem_of(config.problem)
    n_genes = problem.space.n_genes
    if n_genes > LARGE_ENUMERATION_GENES and not allow_large:
        hours = 2**n_genes * 1e-3 / 3600
        raise ConfigError(
            f"problem {config.problem.name!r} has 2^{n_genes} = {2**n_genes:,} genomes, more "
            f"than 2^{LARGE_ENUMERATION_GENES}: decoding them all takes about {hours:,.0f} "
            "hours at a millisecond each; pass --allow-large (allow_large=True) to enumerate "
            "anyway"
        )
    check_output(config.output, config.source)
    run_dir = enumeration_dir(config)
    run_dir.mkdir(parents=True, exist_ok=True)
    path = store_path(run_dir)
    with RunLock(run_dir), executor_of(config, executor) as ex:
        store = _open_store(config, problem, path, resume)
        progress = progress or Progress()
        try:
            calls, invalid = _enumerate(config, problem, store, ex, progress)
        except BaseException as err:
            record_failure(store, err)
            raise
        finally:
            progress.close()
            store.close()
    designs = read_table(run_dir, "designs")
    valid = designs["valid"].to_numpy(dtype=bool)
    F = designs.loc[valid, list(problem.objectives)].to_numpy(dtype=float)
    return EnumerationResult(
        run_dir=run_dir,
        store=path,
        genomes=2**problem.space.n_genes,
        designs=len(designs),
        valid_designs=int(valid.sum()),
        evaluator_calls=calls,
        front=int(non_dominated_mask(F).sum()) if len(F) else 0,
        invalid=dict(invalid),
    )


def _open_store(config: ExperimentConfig, problem, path: Path, resume: bool) -> Store:
    info = {
        "name": config.name,
        "problem": config.search_dict()["problem"],
        **built_from(config, problem),
    }
    discard_partial(path)
    if not (resume and path.exists()):
        store = Store.create(
            path,
            kind="enumeration",
            problem=config.problem.name,
            objectives=problem.objectives,
            seed=None,
            config=info,
            executor=asdict(config.executor),
        )
        # a decoding belongs to the store it was made for (whose config names the anchors its
        # design keys depend on): a new store decodes afresh
        (path.parent / DECODED).unlink(missing_ok=True)
        return store
    store = Store.open(path)
    if store.run_info()["config"] != info:
        store.close()
        raise ConfigError(f"cannot resume {path}: it enumerates another problem")
    store.begin_session(info, asdict(config.executor))
    return store


def _enumerate(
    config, problem, store: Store, executor: Executor, progress: Progress
) -> tuple[int, Counter]:
    """Decode, evaluate and store every design; return the evaluator calls and the invalid
    genomes by reason."""
    checkpoint = enumeration_dir(config) / DECODED
    found = decode_all(problem.space, executor, checkpoint=checkpoint)
    reps = found.representatives()
    n = problem.space.n_genes
    progress.start(f"{config.name} enumeration", None, len(reps))

    def on_record(record, _generation) -> None:
        store.add_record(record, 0)
        progress.evaluated()

    evaluations = Evaluations(problem, executor, store.records(), on_record)
    evaluations.evaluate_keys([(k, as_genome(i, n)) for k, i in reps], 0)
    store.add_genomes(
        (genome_string(as_genome(i, n)), evaluations.cache[k].design, k, None, 0)
        for k, genomes in found.genomes.items()
        for i in genomes
    )
    invalid = Counter(found.invalid)
    for k, genomes in found.genomes.items():
        if not evaluations.cache[k].valid:
            invalid[evaluations.cache[k].reason] += len(genomes)
    store.finish(
        "completed",
        "every genome enumerated",
        generations=0,
        n_eval=len(reps),
        unique_designs=len(reps),
        invalid=invalid,
    )
    checkpoint.unlink()  # every genome is in the store now
    return evaluations.n_calls, invalid
