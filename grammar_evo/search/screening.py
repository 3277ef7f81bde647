"""Surrogate screening around any pymoo algorithm: decode many candidates, evaluate few.

:class:`Screened` wraps an inner pymoo algorithm (NSGA-II by default, see
:mod:`grammar_evo.search.algorithms`) through its ask/tell interface. Every generation it
gathers a pool of unseen candidate designs — offspring the inner algorithm proposes (asked
``pool`` times), the neighbours of the front found so far (each front design with one gene
flipped: one strip group deleted or restored, the similarity algebra's smallest step) and
random genomes — decodes them (cheap beside an evaluation), predicts their objectives with a
ridge model fitted to every valid evaluation of the run (:func:`~grammar_evo.search.models.
fit_surrogate`), evaluates the ``pop_size`` candidates whose predictions rank best
(non-dominated sorting and crowding) and tells the inner algorithm the results, so that its
population, selection and survival stay its own. Candidates not chosen stay in the running.

Long runs (past enumeration: thousands of evaluations) would make every generation dearer than
the last — the pool and the model's training set grow with the run — so two bounds apply, both
beyond the budgets the settings were validated on (:data:`POOL_LIMIT`, :data:`EXACT_REFIT`):
the pool keeps its most promising candidates only, and the model is refitted once the
evaluations have grown by :data:`REFIT_GROWTH` since the last fit instead of every generation.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.duplicate import DuplicateElimination
from pymoo.core.population import Population
from pymoo.core.termination import NoTermination
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from scipy.special import ndtr

from grammar_evo.search.models import fit_surrogate
from grammar_evo.search.pools import (
    design_features,
    evaluated_front,
    model_target,
    most_promising,
    take,
)

POOL_LIMIT = 20_000
"""Most unevaluated candidates kept between generations: past it, those least likely to be
non-dominated are dropped (validated runs of up to 2,000 evaluations decode fewer than 17,000
candidates in all, so this never binds there)."""
EXACT_REFIT = 2_000
"""Up to this many valid evaluations the surrogate is refitted every generation."""
REFIT_GROWTH = 0.05
"""Past :data:`EXACT_REFIT`, the surrogate is refitted once the valid evaluations have grown
by this fraction since its last fit (a fit costs n·p² for n designs and p terms; 5 % more
data barely moves it)."""


def dominated_probability(mean: np.ndarray, sigma: np.ndarray, points: np.ndarray) -> np.ndarray:
    """P(point j dominates candidate i) for predicted candidates (``mean`` (n, m), errors
    ``sigma`` (m,), independent Gaussian) and known ``points`` (p, m), minimisation: the
    product over objectives of P(candidate worse than the point); returns (n, p)."""
    z = (mean[:, None, :] - points[None, :, :]) / sigma
    return np.prod(ndtr(z), axis=2)


def non_dominated_probability(mean: np.ndarray, sigma: np.ndarray, front: np.ndarray) -> np.ndarray:
    """P(no design of ``front`` dominates candidate i), (n,), for predictions ``mean`` (n, m)
    with errors ``sigma`` (m,) (see :func:`dominated_probability`)."""
    sigma = np.maximum(np.asarray(sigma, dtype=float), 1e-9)
    return np.prod(1.0 - dominated_probability(mean, sigma, front), axis=1)


def believer_batch(
    mean: np.ndarray,
    sigma: np.ndarray,
    front: np.ndarray,
    size: int,
    alive: np.ndarray | None = None,
) -> np.ndarray:
    """Indices of ``size`` candidates chosen one by one for the highest probability of not
    being dominated by ``front`` nor by the candidates chosen before them (each believed at
    its prediction, with twice the variance): a batch spread along the predicted front.

    Parameters
    ----------
    mean : array (n, m)
        Predicted objectives of the candidates (minimised).
    sigma : array (m,)
        Prediction error per objective (floored at 1e-9).
    front : array (p, m)
        Objectives of the non-dominated designs evaluated so far.
    size : int
    alive : array (n,), optional
        :func:`non_dominated_probability` of the candidates, when already computed.
    """
    sigma = np.maximum(np.asarray(sigma, dtype=float), 1e-9)
    if alive is None:
        alive = non_dominated_probability(mean, sigma, front)
    alive = np.array(alive, dtype=float)
    chosen: list[int] = []
    for _ in range(min(size, len(mean))):
        score = alive.copy()
        score[chosen] = -1.0
        pick = int(np.argmax(score))
        chosen.append(pick)
        alive *= (
            1.0 - dominated_probability(mean, sigma * np.sqrt(2.0), mean[pick : pick + 1])[:, 0]
        )
    return np.array(chosen, dtype=int)


class Screened(Algorithm):
    """Surrogate screening of the offspring of ``inner``.

    Parameters
    ----------
    inner : pymoo Algorithm
        The engine (set up here with the same problem and seed, never terminated by itself).
    sampling : pymoo Sampling
        Random genomes for the first generation and the pool's random share.
    eliminate_duplicates : DuplicateElimination
        By design key, rejecting designs the run evaluated.
    evaluations : Evaluations
        The run's decoding memo: candidates' descriptors come from their decodings.
    pop_size : int
        Designs evaluated per generation.
    pool : int
        Times the inner algorithm is asked for offspring per generation.
    neighbours : bool
        Whether the front's one-gene neighbours join the pool (a random subset of at most
        ``pool × pop_size`` of them per generation).
    n_random : int
        Random candidates added to the pool per generation.
    n_initial : int, optional
        Designs of the first generation (default ``2 × pop_size``), the supermesh (every gene
        set) first.
    pool_limit : int
        Most candidates kept in the pool between generations (:data:`POOL_LIMIT`).
    exact_refit : int
        Valid evaluations up to which the model is refitted every generation
        (:data:`EXACT_REFIT`); past them, after :data:`REFIT_GROWTH` more.
    """

    def __init__(
        self,
        inner: Algorithm,
        sampling,
        eliminate_duplicates: DuplicateElimination,
        evaluations,
        pop_size: int,
        pool: int = 10,
        neighbours: bool = True,
        n_random: int = 0,
        n_initial: int | None = None,
        pool_limit: int = POOL_LIMIT,
        exact_refit: int = EXACT_REFIT,
        **kwargs,
    ):
        super().__init__(**kwargs)
        self.inner = inner
        self.sampling = sampling
        self.eliminate_duplicates = eliminate_duplicates
        self.evaluations = evaluations
        self.pop_size = pop_size
        self.pool = pool
        self.neighbours = neighbours
        self.n_random = n_random
        self.n_initial = n_initial or 2 * pop_size
        self.pool_limit = pool_limit
        self.exact_refit = exact_refit
        self.model = None
        self.fitted_on = 0
        self.found = Population.empty()
        self.candidates = Population.empty()

    def _setup(self, problem, **kwargs):
        self.inner.setup(problem, seed=self.seed, termination=NoTermination())

    def _unseen(self, pop: Population, other: Population | None = None) -> Population:
        """``pop`` without designs the run evaluated, repeated designs, or designs of
        ``other``."""
        pop = self.eliminate_duplicates.do(pop)
        return self.eliminate_duplicates.do(pop, other) if other is not None and len(other) else pop

    def _random(self, n: int, tries: int = 20) -> Population:
        off = Population.empty()
        for _ in range(tries):
            if len(off) >= n:
                break
            new = self.sampling(self.problem, n - len(off), random_state=self.random_state)
            off = Population.merge(off, self._unseen(new, off))
        return off[:n]

    def _initialize_infill(self):
        supermesh = Population.new(X=np.ones((1, self.problem.n_var), dtype=bool))
        first = self._unseen(supermesh)
        return Population.merge(first, self._random(self.n_initial - len(first), 50))

    def _front_neighbours(self) -> Population:
        if not self.neighbours or len(self.pop) == 0:
            return Population.empty()
        X = np.asarray(self.pop.get("X"), dtype=bool)
        flips = np.repeat(X, X.shape[1], axis=0)
        idx = np.arange(len(flips))
        flips[idx, idx % X.shape[1]] ^= True
        limit = self.pool * self.pop_size  # as many as the inner algorithm offers, at most
        if len(flips) > limit:
            flips = flips[self.random_state.choice(len(flips), limit, replace=False)]
        return Population.new(X=flips)

    def _gather(self) -> None:
        fresh = Population.empty()
        for _ in range(self.pool):
            asked = self.inner.ask()
            if asked is not None and len(asked):
                fresh = Population.merge(fresh, Population.new(X=asked.get("X")))
        fresh = Population.merge(fresh, self._front_neighbours())
        if self.n_random:
            fresh = Population.merge(fresh, self._random(self.n_random))
        self.candidates = Population.merge(self.candidates, self._unseen(fresh, self.candidates))
        # candidates evaluated meanwhile (e.g. chosen under another genome) drop out
        self.candidates = self._unseen(self.candidates)

    def _features(self, pop: Population) -> tuple[np.ndarray, np.ndarray]:
        return design_features(self.evaluations, pop)

    def _infill(self):
        self._gather()
        if len(self.candidates) == 0:
            self.termination.force_termination = True
            return None
        feasible = self.found[self.found.get("feas")]
        if len(self.candidates) <= self.pop_size or len(feasible) < 2:
            chosen = np.arange(min(self.pop_size, len(self.candidates)))
        else:
            target = model_target(feasible.get("F"))
            model = self._model(feasible, target)
            mean = model.predict(*self._features(self.candidates))
            front = target[NonDominatedSorting().do(target, only_non_dominated_front=True)]
            alive = non_dominated_probability(mean, model.loo_rmse, front)
            chosen = believer_batch(mean, model.loo_rmse, front, self.pop_size, alive)
            infill, self.candidates = take(self.candidates, chosen)
            self.candidates = most_promising(
                self.candidates, np.delete(alive, chosen), self.pool_limit
            )
            return infill
        infill, self.candidates = take(self.candidates, chosen)
        return infill

    def _model(self, feasible: Population, target: np.ndarray):
        """The surrogate of the evaluations ``feasible`` (objectives ``target``), refitted on
        the schedule of the module docstring."""
        n = len(feasible)
        if self.model is None or n <= self.exact_refit or n >= (1 + REFIT_GROWTH) * self.fitted_on:
            self.model = fit_surrogate(*self._features(feasible), target)
            self.fitted_on = n
        return self.model

    def _initialize_advance(self, infills=None, **kwargs):
        self._advance(infills)

    def _advance(self, infills=None, **kwargs):
        self.inner.tell(infills=infills)
        self.found = Population.merge(self.found, infills)
        self.pop = evaluated_front(self.found)
