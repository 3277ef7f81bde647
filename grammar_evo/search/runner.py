"""Running a search: pymoo ask-and-tell, evaluations through the cache, every step stored.

Resume is by replay. A run is a deterministic function of its config and seed: pymoo draws
from the algorithm's own seeded generator, and the cache returns identical records whether an
evaluation is computed or read back. So a resumed run starts again from generation 1 with the
same seed and the stored evaluations as its cache: completed generations are re-derived
exactly, at the cost of decoding only, each re-derived generation is checked against the stored
one, and the run continues where the killed one stopped. Only evaluations in flight at the kill
are computed again.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from pymoo.core.termination import Termination

from grammar_evo.config import ExperimentConfig
from grammar_evo.design.identity import design_id
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import genome_string
from grammar_evo.errors import ConfigError
from grammar_evo.memory import check_memory
from grammar_evo.search.algorithms import make_algorithm
from grammar_evo.search.cache import Evaluations
from grammar_evo.search.executors import Executor, make_executor
from grammar_evo.search.operators import make_operators
from grammar_evo.search.problem import DesignSearchProblem, genomes_of
from grammar_evo.search.progress import Progress
from grammar_evo.search.records import Record
from grammar_evo.search.store import Store, store_path
from grammar_evo.search.termination import describe_stop, make_termination


@dataclass(frozen=True)
class SearchResult:
    """The outcome of one seed's run.

    ``unique_designs`` counts the designs the run evaluated (stored ones reused on resume
    included); ``evaluator_calls`` the evaluations computed in this session; ``n_eval`` is
    pymoo's count (every individual it was given to evaluate).
    """

    run_dir: Path
    store: Path
    seed: int
    status: str
    stop_reason: str
    generations: int
    n_eval: int
    unique_designs: int
    valid_designs: int
    evaluator_calls: int
    reused: int
    front: tuple[str, ...]
    resumed: bool


class _Front:
    """The non-dominated valid designs of a run so far (ties kept), updated incrementally."""

    def __init__(self, n_obj: int):
        self.ids: list[str] = []
        self.F = np.empty((0, n_obj))
        self.n_valid = 0

    def add(self, records: list[Record], objectives) -> None:
        valid = [r for r in records if r.valid]
        if not valid:
            return
        self.n_valid += len(valid)
        ids = self.ids + [r.design for r in valid]
        F = np.vstack([self.F, [r.objectives(objectives) for r in valid]])
        keep = non_dominated_mask(F)
        self.ids = [i for i, k in zip(ids, keep, strict=True) if k]
        self.F = F[keep]


def _check_resumable(store: Store, search: dict) -> None:
    info = store.run_info()
    if info["kind"] != "search":
        raise ConfigError(f"{store.path} holds a {info['kind']} run, not a search")
    old = {k: v for k, v in info["config"].items() if k != "termination"}
    new = {k: v for k, v in search.items() if k != "termination"}
    for key in new:
        if old.get(key) != new[key]:
            raise ConfigError(f"cannot resume {store.path}: its {key} is {old.get(key)!r}, the "
                              f"config's is {new[key]!r} (only termination and executor may "
                              "change on resume)")


def _open_store(config: ExperimentConfig, seed: int, search: dict, objectives: tuple[str, ...],
                resume: bool) -> tuple[Store, bool]:
    path = store_path(config.run_dir(seed))
    if resume and path.exists():
        store = Store.open(path)
        try:
            _check_resumable(store, search)
        except ConfigError:
            store.close()
            raise
        store.begin_session(search, asdict(config.executor))
        return store, True
    return Store.create(path, kind="search", problem=config.problem.name,
                        objectives=objectives, seed=seed, config=search,
                        executor=asdict(config.executor)), False


def open_executor(config: ExperimentConfig) -> Executor:
    """The executor of ``config``.

    Raises
    ------
    ConfigError
        If the executor is not allowed, or the Dask scheduler cannot be reached.
    """
    e = config.executor
    try:
        return make_executor(e.kind, e.workers, e.scheduler)
    except OSError as err:  # distributed raises OSError (or its TimeoutError) on connection
        raise ConfigError(f"cannot reach the Dask scheduler at {e.scheduler}: {err}") from err


def run_search(config: ExperimentConfig, seed: int | None = None, *, resume: bool = False,
               executor: Executor | None = None, progress: Progress | None = None,
               extra_termination: tuple[Termination, ...] = (),
               problem: DesignProblem | None = None) -> SearchResult:
    """Run one seed of ``config``; store everything in its run directory.

    Parameters
    ----------
    config : ExperimentConfig
    seed : int, optional
        Default: the config's first seed.
    resume : bool
        Continue the run stored in the run directory (a new run if there is none).
    executor : Executor, optional
        Default: the config's executor (created and closed here).
    progress : Progress, optional
    extra_termination : pymoo terminations, optional
        Criteria added to the config's (e.g. a benchmark's "front recovered").
    problem : DesignProblem, optional
        The problem to search (default: the registered problem the config's ``[problem]``
        names, see :func:`grammar_evo.design.registry.get_problem`).

    Raises
    ------
    ConfigError
        If the problem or a parameter is not allowed, the run directory holds a run and
        ``resume`` is false, or the stored run is another search or diverges on replay.
    """
    from grammar_evo.design.registry import get_problem

    seed = config.seeds[0] if seed is None else seed
    if problem is None:
        problem = get_problem(config.problem.name, **config.problem.params)
    check_memory(config, problem.space.n_genes, len(problem.objectives))
    search = {**config.search_dict(), "seed": seed}
    own_executor = executor is None
    if own_executor:
        executor = open_executor(config)
    progress = progress or Progress()
    try:
        store, resumed = _open_store(config, seed, search, tuple(problem.objectives), resume)
        try:
            return _search(config, seed, problem, store, executor, progress, extra_termination,
                           resumed)
        finally:
            progress.close()
            store.close()
    finally:
        if own_executor:
            executor.close()


def _search(config, seed, problem, store, executor, progress, extra, resumed):
    cache = store.records() if resumed else {}
    completed = 0

    def on_record(record: Record, first_seen: int) -> None:
        store.add_record(record, first_seen)
        progress.evaluated()

    evaluations = Evaluations(problem, executor, cache, on_record)
    pymoo_problem = DesignSearchProblem(problem, evaluations,
                                        constrained=config.algorithm.name != "moead")
    algorithm = make_algorithm(config.algorithm,
                               make_operators(config.operators, problem.space.n_genes),
                               pymoo_problem)
    termination = make_termination(config.termination, *extra)
    algorithm.setup(pymoo_problem, seed=seed, termination=termination)
    front = _Front(len(problem.objectives))
    progress.start(f"{config.name} seed {seed}", config.termination.generations,
                   config.termination.unique_evaluations)
    status, stop = "completed", None
    try:
        while algorithm.has_next():
            pop = algorithm.ask()
            if pop is None or len(pop) == 0:
                status = "exhausted"
                stop = (f"no unseen design left after {evaluations.n_unique} unique designs: "
                        "100 rounds of mating (or sampling) found none, the design space is "
                        "exhausted")
                break
            generation = algorithm.n_gen
            n_designs, n_genomes = len(evaluations.run_designs), len(evaluations.run_genomes)
            algorithm.evaluator.eval(pymoo_problem, pop, algorithm=algorithm)
            algorithm.tell(infills=pop)
            new_keys = list(evaluations.run_designs)[n_designs:]
            front.add([evaluations.cache[k] for k in new_keys], problem.objectives)
            _store_generation(store, evaluations, algorithm, generation, len(pop), front,
                              list(evaluations.run_genomes)[n_genomes:])
            completed = generation
            progress.generation(generation, evaluations.n_unique, front.n_valid, len(front.ids))
    except KeyboardInterrupt:
        _finish(store, evaluations, "interrupted", "interrupted", completed, algorithm)
        raise
    stop = stop or describe_stop(termination)
    _finish(store, evaluations, status, stop, completed, algorithm)
    return SearchResult(
        run_dir=store.path.parent, store=store.path, seed=seed,
        status=status, stop_reason=stop, generations=completed,
        n_eval=algorithm.evaluator.n_eval, unique_designs=evaluations.n_unique,
        valid_designs=front.n_valid, evaluator_calls=evaluations.n_calls,
        reused=evaluations.n_reused, front=tuple(sorted(front.ids)), resumed=resumed)


def _design_of(evaluations: Evaluations, genome) -> str | None:
    key = evaluations.decode(genome).key
    return None if key is None else design_id(key)


def _store_generation(store: Store, evaluations: Evaluations, algorithm, generation: int,
                      offspring: int, front: _Front, new_genomes: list) -> None:
    """Store the generation's new genomes and its row; on replay, check it against the stored
    row instead."""
    store.add_genomes(
        (genome_string(g), _design_of(evaluations, g), evaluations.decode(g).key,
         evaluations.decode(g).reason, generation) for g in new_genomes)
    population = genomes_of(algorithm.pop.get("X"))
    row = {
        "generation": generation, "offspring": offspring, "n_eval": algorithm.evaluator.n_eval,
        "unique_designs": evaluations.n_unique, "valid_designs": front.n_valid,
        "front_size": len(front.ids),
        "population": [_design_of(evaluations, g) for g in population],
        "population_genomes": [genome_string(g) for g in population],
        "front": sorted(front.ids),
        "ideal": front.F.min(axis=0).tolist() if len(front.ids) else None,
        "nadir": front.F.max(axis=0).tolist() if len(front.ids) else None,
    }
    stored = store.generation(generation)
    if stored is None:
        store.add_generation(row)
    elif stored != row:
        changed = sorted(k for k in row if stored[k] != row[k])
        raise ConfigError(
            f"cannot resume {store.path}: replaying generation {generation} gives another "
            f"{', '.join(changed)} than stored (did the problem, its evaluator or a package "
            "change?); start a new run directory")


def invalid_counts(evaluations: Evaluations) -> Counter:
    """Genomes of the run that are invalid, by reason (decoding's or evaluator's)."""
    counts: Counter = Counter()
    for genome in evaluations.run_genomes:
        d = evaluations.decode(genome)
        if d.key is None:
            counts[d.reason] += 1
        elif not evaluations.cache[d.key].valid:
            counts[evaluations.cache[d.key].reason] += 1
    return counts


def _finish(store, evaluations, status, stop, generations, algorithm) -> None:
    store.finish(status, stop, generations=generations, n_eval=algorithm.evaluator.n_eval,
                 unique_designs=evaluations.n_unique, invalid=invalid_counts(evaluations))


def run_experiment(config: ExperimentConfig, *, resume: bool = False,
                   executor: Executor | None = None,
                   progress: Progress | None = None) -> list[SearchResult]:
    """Run every seed of ``config`` (one run directory each) on one executor."""
    own = executor is None
    if own:
        executor = open_executor(config)
    try:
        return [run_search(config, seed, resume=resume, executor=executor, progress=progress)
                for seed in config.seeds]
    finally:
        if own:
            executor.close()
