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

import sqlite3
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager, suppress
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
from grammar_evo.search.algorithms import handles_constraints, make_algorithm
from grammar_evo.search.cache import Evaluations
from grammar_evo.search.executors import Executor, make_executor
from grammar_evo.search.operators import make_operators
from grammar_evo.search.problem import DesignSearchProblem, genomes_of
from grammar_evo.search.progress import Progress
from grammar_evo.search.records import Record
from grammar_evo.search.rundir import RunLock, check_output
from grammar_evo.search.store import Store, store_path
from grammar_evo.search.store_files import discard_partial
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


@dataclass(frozen=True)
class SearchContext:
    """What one session of a run works with; ``session`` is the run row's config (the
    search dict with its seed) and ``resumed`` whether the store held the run already."""

    config: ExperimentConfig
    seed: int
    problem: DesignProblem
    store: Store
    executor: Executor
    progress: Progress
    extra_termination: tuple[Termination, ...]
    session: dict
    resumed: bool


class _Search:
    """The moving parts of a session: the cache, the pymoo problem and algorithm, the front so
    far, the last completed generation, and whether the session has begun writing (a resumed
    run writes nothing while it only replays stored generations)."""

    def __init__(self, ctx: SearchContext):
        self.ctx = ctx
        self.stored = ctx.store.records() if ctx.resumed else {}
        self.evaluations = Evaluations(
            ctx.problem, ctx.executor, dict(self.stored), self._on_record
        )
        self.problem = DesignSearchProblem(
            ctx.problem, self.evaluations, constrained=handles_constraints(ctx.config.algorithm)
        )
        operators = make_operators(ctx.config.operators, ctx.problem.space.n_genes)
        self.algorithm = make_algorithm(ctx.config.algorithm, operators, self.problem)
        self.termination = make_termination(ctx.config.termination, *ctx.extra_termination)
        self.algorithm.setup(self.problem, seed=ctx.seed, termination=self.termination)
        self.front = _Front(len(ctx.problem.objectives))
        self.completed = 0
        self.writing = not ctx.resumed

    def begin_writing(self) -> None:
        """Start the resumed session in the run row (once), before its first write."""
        if not self.writing:
            self.ctx.store.begin_session(self.ctx.session, asdict(self.ctx.config.executor))
            self.writing = True

    def _on_record(self, record: Record, first_seen: int) -> None:
        self.begin_writing()
        self.ctx.store.add_record(record, first_seen)
        self.ctx.progress.evaluated()

    def finish(self, status: str, stop: str) -> None:
        """Record the end of the session; ``unique_designs`` counts the stored designs, which
        include those of an unfinished generation when an error ends the run."""
        self.begin_writing()
        self.ctx.store.finish(
            status,
            stop,
            generations=self.completed,
            n_eval=self.algorithm.evaluator.n_eval,
            unique_designs=self.ctx.store.n_designs(),
            invalid=invalid_counts(self.evaluations),
        )


def _check_resumable(store: Store, search: dict) -> None:
    info = store.run_info()
    if info["kind"] != "search":
        raise ConfigError(f"{store.path} holds a {info['kind']} run, not a search")
    old = {k: v for k, v in info["config"].items() if k != "termination"}
    new = {k: v for k, v in search.items() if k != "termination"}
    for key in new:
        if old.get(key) != new[key]:
            raise ConfigError(
                f"cannot resume {store.path}: its {key} is {old.get(key)!r}, the "
                f"config's is {new[key]!r} (only termination and executor may "
                "change on resume)"
            )


def _open_store(
    config: ExperimentConfig, run_dir: Path, search: dict, objectives: tuple[str, ...], resume: bool
) -> tuple[Store, bool]:
    """The run's store (resumed, or created) and whether it was resumed; the caller holds the
    run directory's lock."""
    path = store_path(run_dir)
    discard_partial(path)
    if resume and path.exists():
        store = Store.open(path)
        try:
            _check_resumable(store, search)
        except ConfigError:
            store.close()
            raise
        return store, True
    return Store.create(
        path,
        kind="search",
        problem=config.problem.name,
        objectives=objectives,
        seed=search["seed"],
        config=search,
        executor=asdict(config.executor),
    ), False


def open_executor(config: ExperimentConfig) -> Executor:
    """The executor of ``config``.

    Raises
    ------
    ConfigError
        If the executor is not allowed, or the Dask scheduler cannot be reached.
    """
    e = config.executor
    try:
        return make_executor(
            e.kind, e.workers, e.scheduler, timeout=e.timeout, worker_timeout=e.worker_timeout
        )
    except OSError as err:  # distributed raises OSError (or its TimeoutError) on connection
        raise ConfigError(f"cannot reach the Dask scheduler at {e.scheduler}: {err}") from err


def run_search(
    config: ExperimentConfig,
    seed: int | None = None,
    *,
    resume: bool = False,
    executor: Executor | None = None,
    progress: Progress | None = None,
    extra_termination: tuple[Termination, ...] = (),
    problem: DesignProblem | None = None,
) -> SearchResult:
    """Run one seed of ``config``; store everything in its run directory, which no other
    process may use meanwhile (:class:`~grammar_evo.search.rundir.RunLock`).

    A session that ends by an error is recorded in the run row (status ``failed``, the error
    as its stop reason) and the error raised again. A resumed run writes nothing while it
    replays stored generations, so a resume that fails there (the replay diverges, or the
    termination would stop before the stored run ends) leaves the store as it was.

    Parameters
    ----------
    config : ExperimentConfig
    seed : int, optional
        Default: the config's first seed.
    resume : bool
        Continue the run stored in the run directory (a new run if there is none), with the
        config's termination, which may be longer than the stored run's but not shorter.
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
        If the output is not allowed, another process uses the run directory, the problem or
        a parameter is not allowed, the run directory holds a run and ``resume`` is false, or
        the stored run is another search, diverges on replay or goes beyond the termination.
    StoreError
        If the stored run's store is damaged or read-only.

    Examples
    --------
    >>> import tempfile
    >>> config = ge.parse_config({"problem": {"name": "toy"}, "output": tempfile.mkdtemp(),
    ...                           "executor": {"kind": "serial"}, "algorithm": {"pop_size": 4},
    ...                           "termination": {"generations": 3}})
    >>> result = ge.run_search(config)
    >>> result.status, result.generations, result.unique_designs <= 4  # the toy has 4 designs
    ('completed', 3, True)
    """
    from grammar_evo.spec.build import built_from, problem_of

    seed = config.seeds[0] if seed is None else seed
    if problem is None:
        problem = problem_of(config.problem)
    check_memory(config, problem.space.n_genes, len(problem.objectives))
    check_output(config.output, config.source)
    run_dir = config.run_dir(seed)
    run_dir.mkdir(parents=True, exist_ok=True)
    with RunLock(run_dir), executor_of(config, executor) as ex:
        search = {**config.search_dict(), "seed": seed, **built_from(config, problem)}
        store, resumed = _open_store(config, run_dir, search, tuple(problem.objectives), resume)
        progress = progress or Progress()
        try:
            return _search(
                SearchContext(
                    config,
                    seed,
                    problem,
                    store,
                    ex,
                    progress,
                    tuple(extra_termination),
                    search,
                    resumed,
                )
            )
        finally:
            progress.close()
            store.close()


@contextmanager
def executor_of(config: ExperimentConfig, executor: Executor | None) -> Iterator[Executor]:
    """``executor``, or the config's, created here and closed on leaving."""
    if executor is not None:
        yield executor
        return
    own = open_executor(config)
    try:
        yield own
    finally:
        own.close()


def _search(ctx: SearchContext) -> SearchResult:
    s = _Search(ctx)
    ctx.progress.start(
        f"{ctx.config.name} seed {ctx.seed}",
        ctx.config.termination.generations,
        ctx.config.termination.unique_evaluations,
    )
    try:
        status, stop = _generations(s)
        _check_not_shortened(s)
        s.finish(status, stop)
    except BaseException as err:
        if s.writing:  # the counts too, so that the row matches what was stored
            with suppress(sqlite3.Error):
                s.finish(*ended_by(err))
        raise
    return _result(s, status, stop)


def _generations(s: _Search) -> tuple[str, str]:
    """Run generations until the termination or exhaustion; return the status and why."""
    algorithm, evaluations = s.algorithm, s.evaluations
    while algorithm.has_next():
        pop = algorithm.ask()
        if pop is None or len(pop) == 0:
            return "exhausted", (
                f"no unseen design left after {evaluations.n_unique} unique "
                "designs: 100 rounds of mating (or sampling) found none, the "
                "design space is exhausted"
            )
        generation = algorithm.n_gen
        n_designs, n_genomes = len(evaluations.run_designs), len(evaluations.run_genomes)
        algorithm.evaluator.eval(s.problem, pop, algorithm=algorithm)
        algorithm.tell(infills=pop)
        new_keys = list(evaluations.run_designs)[n_designs:]
        s.front.add([evaluations.cache[k] for k in new_keys], s.ctx.problem.objectives)
        _store_generation(s, generation, len(pop), list(evaluations.run_genomes)[n_genomes:])
        s.completed = generation
        s.ctx.progress.generation(
            generation, evaluations.n_unique, s.front.n_valid, len(s.front.ids)
        )
    return "completed", describe_stop(s.termination)


def _check_not_shortened(s: _Search) -> None:
    """Refuse to end a resumed run before the end of its stored data: its row would then
    contradict the generations and designs stored beyond (and shortening would lose them).

    Raises
    ------
    ConfigError
        If the store holds a generation after the last completed one, or designs the run
        never reached.
    """
    store = s.ctx.store
    last = store.last_generation()
    unreached = set(s.stored) - set(s.evaluations.run_designs)
    if last <= s.completed and not unreached:
        return
    old = store.run_info()["config"]["termination"]
    raise ConfigError(
        f"cannot resume {store.path} with [termination] {_terms(s.ctx.session['termination'])}:"
        f" the run would stop at generation {s.completed}, but the store holds {last} "
        f"generations and {len(s.stored)} designs (its termination: {_terms(old)}); a run "
        "cannot be shortened: resume with a termination at least as long, or start a new run "
        "directory"
    )


def _terms(termination: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in termination.items() if v is not None)


def ended_by(err: BaseException) -> tuple[str, str]:
    """The status and stop reason of a session that ``err`` ended: ``interrupted`` for a
    KeyboardInterrupt, else ``failed`` and the error's message."""
    if isinstance(err, KeyboardInterrupt):
        return "interrupted", "interrupted"
    return "failed", f"{type(err).__name__}: {err}"


def record_failure(store: Store, err: BaseException) -> None:
    """Record in ``store`` that its session ended by ``err`` (see :func:`ended_by`), if the
    store can still be written: it may be what failed (a full disk)."""
    with suppress(sqlite3.Error):
        store.end_session(*ended_by(err))


def _result(s: _Search, status: str, stop: str) -> SearchResult:
    store, evaluations = s.ctx.store, s.evaluations
    return SearchResult(
        run_dir=store.path.parent,
        store=store.path,
        seed=s.ctx.seed,
        status=status,
        stop_reason=stop,
        generations=s.completed,
        n_eval=s.algorithm.evaluator.n_eval,
        unique_designs=evaluations.n_unique,
        valid_designs=s.front.n_valid,
        evaluator_calls=evaluations.n_calls,
        reused=evaluations.n_reused,
        front=tuple(sorted(s.front.ids)),
        resumed=s.ctx.resumed,
    )


def _design_of(evaluations: Evaluations, genome) -> str | None:
    key = evaluations.decode(genome).key
    return None if key is None else design_id(key)


def _store_generation(s: _Search, generation: int, offspring: int, new_genomes: list) -> None:
    """Store the generation's new genomes and its row; on replay, check it against the stored
    row instead.

    Raises
    ------
    ConfigError
        If the replayed generation differs from the stored one.
    """
    store, evaluations, front = s.ctx.store, s.evaluations, s.front
    population = genomes_of(s.algorithm.pop.get("X"))
    row = {
        "generation": generation,
        "offspring": offspring,
        "n_eval": s.algorithm.evaluator.n_eval,
        "unique_designs": evaluations.n_unique,
        "valid_designs": front.n_valid,
        "front_size": len(front.ids),
        "population": [_design_of(evaluations, g) for g in population],
        "population_genomes": [genome_string(g) for g in population],
        "front": sorted(front.ids),
        "ideal": front.F.min(axis=0).tolist() if len(front.ids) else None,
        "nadir": front.F.max(axis=0).tolist() if len(front.ids) else None,
    }
    stored = store.generation(generation)
    if stored is None:
        s.begin_writing()
        store.add_genomes(
            (
                genome_string(g),
                _design_of(evaluations, g),
                evaluations.decode(g).key,
                evaluations.decode(g).reason,
                generation,
            )
            for g in new_genomes
        )
        store.add_generation(row)
    elif stored != row:
        changed = sorted(k for k in row if stored[k] != row[k])
        raise ConfigError(
            f"cannot resume {store.path}: replaying generation {generation} gives another "
            f"{', '.join(changed)} than stored (did the problem, its evaluator or a package "
            "change?); start a new run directory"
        )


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


def run_experiment(
    config: ExperimentConfig,
    *,
    resume: bool = False,
    executor: Executor | None = None,
    progress: Progress | None = None,
) -> list[SearchResult]:
    """Run every seed of ``config`` (one run directory each) on one executor; raises as
    :func:`run_search`.

    Examples
    --------
    >>> import tempfile
    >>> config = ge.parse_config({"problem": {"name": "toy"}, "output": tempfile.mkdtemp(),
    ...                           "seeds": [1, 2], "executor": {"kind": "serial"},
    ...                           "algorithm": {"pop_size": 4}, "termination": {"generations": 2}})
    >>> [(result.seed, result.run_dir.name) for result in ge.run_experiment(config)]
    [(1, 'seed-1'), (2, 'seed-2')]
    """
    with executor_of(config, executor) as ex:
        return [
            run_search(config, seed, resume=resume, executor=ex, progress=progress)
            for seed in config.seeds
        ]
