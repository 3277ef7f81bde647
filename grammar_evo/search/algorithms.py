"""The algorithms a config can name, built with binary operators and key-based duplicates."""

from __future__ import annotations

from dataclasses import replace
from math import comb

from pymoo.algorithms.moo.moead import ParallelMOEAD
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.moo.nsga3 import NSGA3
from pymoo.algorithms.moo.sms import SMSEMOA
from pymoo.core.algorithm import Algorithm
from pymoo.core.duplicate import (
    DefaultDuplicateElimination,
    DuplicateElimination,
    NoDuplicateElimination,
)
from pymoo.core.population import Population
from pymoo.util.optimum import filter_optimum
from pymoo.util.ref_dirs import get_reference_directions

from grammar_evo.config import AlgorithmConfig
from grammar_evo.errors import ConfigError
from grammar_evo.search.duplicates import KeyDuplicateElimination
from grammar_evo.search.operators import Operators
from grammar_evo.search.problem import DesignSearchProblem
from grammar_evo.search.screening import Screened
from grammar_evo.search.surrogate import SurrogateSearch


class RandomSearch(Algorithm):
    """Random search: each generation samples ``pop_size`` genomes uniformly, rejecting designs
    already evaluated in the run (and duplicates among themselves); keeps the non-dominated
    designs found. Uniform over genomes, so designs decoded by many genomes come up more often.

    Stops (forced termination) when ``n_max_iterations`` samplings in a row find no unseen
    design.
    """

    def __init__(
        self,
        pop_size: int,
        sampling,
        eliminate_duplicates: DuplicateElimination,
        n_max_iterations: int = 100,
        **kwargs,
    ):
        super().__init__(**kwargs)
        self.pop_size = pop_size
        self.sampling = sampling
        self.eliminate_duplicates = eliminate_duplicates
        self.n_max_iterations = n_max_iterations

    def _sample(self) -> Population | None:
        off = Population.empty()
        for _ in range(self.n_max_iterations):
            new = self.sampling(
                self.problem, self.pop_size - len(off), random_state=self.random_state
            )
            new = self.eliminate_duplicates.do(new, off)
            off = Population.merge(off, new[: self.pop_size - len(off)])
            if len(off) >= self.pop_size:
                break
        return off if len(off) else None

    def _initialize_infill(self):
        return self._sample()

    def _infill(self):
        off = self._sample()
        if off is None:
            self.termination.force_termination = True
        return off

    def _advance(self, infills=None, **kwargs):
        # only the best designs matter to random search: keep the current optimum
        self.pop = filter_optimum(Population.merge(self.pop, infills), least_infeasible=True)


def _duplicates(config: AlgorithmConfig, problem: DesignSearchProblem) -> DuplicateElimination:
    if config.duplicates == "key":
        return KeyDuplicateElimination(problem.evaluations, config.reject_evaluated)
    if config.duplicates == "genome":
        return DefaultDuplicateElimination()
    return NoDuplicateElimination()


def default_partitions(n_obj: int, pop_size: int) -> int:
    """The fewest Das-Dennis partitions giving at least ``pop_size`` reference directions."""
    p = 1
    while comb(p + n_obj - 1, n_obj - 1) < pop_size:
        p += 1
    return p


# pymoo's MOEA/D refuses constrained problems: invalid designs rank last by their penalty alone
_UNCONSTRAINED = frozenset({"moead"})


def handles_constraints(config: AlgorithmConfig) -> bool:
    """Whether the algorithm of ``config`` takes a constrained problem: the
    :class:`DesignSearchProblem` to give :func:`make_algorithm` has ``constrained`` set to
    this."""
    return config.name not in _UNCONSTRAINED


def make_algorithm(
    config: AlgorithmConfig, operators: Operators, problem: DesignSearchProblem
) -> Algorithm:
    """Return the pymoo algorithm of ``config`` for ``problem``.

    MOEA/D is pymoo's ``ParallelMOEAD`` (one batch of offspring per generation, so that it can
    be evaluated in parallel) on an unconstrained problem: it has no duplicate elimination, but
    the cache still evaluates each design once.

    Raises
    ------
    ConfigError
        If the name is unknown, or MOEA/D is given a constrained problem.
    """
    if config.screen:  # the configured engine, wrapped by surrogate screening
        return Screened(
            make_algorithm(replace(config, screen=False), operators, problem),
            operators.sampling,
            KeyDuplicateElimination(problem.evaluations, True),
            problem.evaluations,
            config.pop_size,
            pool=config.pool,
            neighbours=config.neighbours,
            n_initial=config.n_initial,
        )
    ops = {
        "sampling": operators.sampling,
        "crossover": operators.crossover,
        "mutation": operators.mutation,
    }
    n_obj = problem.n_obj
    if config.name in ("nsga3", "moead"):
        partitions = config.ref_partitions or default_partitions(n_obj, config.pop_size)
        ref_dirs = get_reference_directions("das-dennis", n_obj, n_partitions=partitions)
    if config.name == "nsga2":
        return NSGA2(
            pop_size=config.pop_size,
            n_offsprings=config.n_offsprings,
            eliminate_duplicates=_duplicates(config, problem),
            **ops,
        )
    if config.name == "nsga3":
        return NSGA3(
            ref_dirs,
            pop_size=config.pop_size,
            n_offsprings=config.n_offsprings,
            eliminate_duplicates=_duplicates(config, problem),
            **ops,
        )
    if config.name == "smsemoa":
        return SMSEMOA(
            pop_size=config.pop_size,
            n_offsprings=config.n_offsprings,
            eliminate_duplicates=_duplicates(config, problem),
            **ops,
        )
    if config.name == "moead":
        if problem.constrained:
            raise ConfigError(
                "algorithm moead needs an unconstrained problem "
                "(DesignSearchProblem(..., constrained=handles_constraints("
                "config)))"
            )
        return ParallelMOEAD(
            ref_dirs,
            n_neighbors=min(config.n_neighbors, len(ref_dirs)),
            prob_neighbor_mating=config.prob_neighbor_mating,
            **ops,
        )
    if config.name == "surrogate":
        return SurrogateSearch(
            config.pop_size,
            operators.sampling,
            operators.crossover,
            operators.mutation,
            KeyDuplicateElimination(problem.evaluations, True),
            problem.evaluations,
            pool=config.pool,
            n_initial=config.n_initial,
        )
    if config.name == "random":
        return RandomSearch(
            config.pop_size, operators.sampling, KeyDuplicateElimination(problem.evaluations, True)
        )
    raise ConfigError(
        f"[algorithm] name must be one of nsga2, nsga3, smsemoa, moead, "
        f"surrogate, random, got {config.name!r}"
    )
