"""Surrogate-assisted search: screen many decoded candidates, evaluate only the promising.

Decoding a genome (strip deletion, density reduction, design key) costs about a millisecond;
evaluating its design costs 20–40. So each generation :class:`SurrogateSearch` breeds a large
pool of candidate genomes from the designs found so far, decodes them all, predicts their
metrics with a quadratic model fitted to every evaluation of the run, and evaluates only the
``pop_size`` candidates whose predictions rank best (non-dominated sorting and crowding on the
predictions). The model reads each genome's bits and the decoded coarse mesh's counts
(:data:`FEATURE_NAMES`), which tell the metrics much of what the bits alone do not: on the
g = 16 pillow member, pairwise bit terms explain 38–70 % of the variance of the metrics, with
the counts 66–83 %.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.duplicate import DuplicateElimination
from pymoo.core.mating import Mating
from pymoo.core.population import Population
from pymoo.operators.selection.rnd import RandomSelection
from pymoo.operators.survival.rank_and_crowding import RankAndCrowding

from grammar_evo.search.pools import design_features, evaluated_front, model_target, take


class QuadraticModel:
    """Least-squares fit of each objective to a quadratic in the bits and in the counts.

    The terms are a constant, every bit, every product of two bits, every (standardised)
    count and every product of two counts.
    """

    def __init__(self, n_bits: int):
        self.n_bits = n_bits
        self._pairs = np.array(list(combinations(range(n_bits), 2)), dtype=np.int64)
        self._mean: np.ndarray | None = None
        self._scale: np.ndarray | None = None
        self._coef: np.ndarray | None = None

    def _terms(self, bits: np.ndarray, counts: np.ndarray) -> np.ndarray:
        b = np.asarray(bits, dtype=float).reshape(-1, self.n_bits)
        c = (np.asarray(counts, dtype=float).reshape(len(b), -1) - self._mean) / self._scale
        i, j = np.triu_indices(c.shape[1])
        parts = [np.ones((len(b), 1)), b, c, c[:, i] * c[:, j]]
        if len(self._pairs):
            parts.append(b[:, self._pairs[:, 0]] * b[:, self._pairs[:, 1]])
        return np.hstack(parts)

    def fit(self, bits: np.ndarray, counts: np.ndarray, objectives: np.ndarray) -> QuadraticModel:
        """Fit to designs given by their ``bits`` (k, n_bits), ``counts`` (k, c) and
        ``objectives`` (k, m); return self. With fewer designs than terms, the least-norm
        solution is taken."""
        counts = np.asarray(counts, dtype=float)
        self._mean = counts.mean(axis=0)
        spread = counts.std(axis=0)
        self._scale = np.where(spread > 0, spread, 1.0)
        self._coef = np.linalg.lstsq(
            self._terms(bits, counts), np.asarray(objectives, dtype=float), rcond=None
        )[0]
        return self

    def predict(self, bits: np.ndarray, counts: np.ndarray) -> np.ndarray:
        """Predicted objectives (k, m).

        Raises
        ------
        RuntimeError
            If the model has not been fitted.
        """
        if self._coef is None:
            raise RuntimeError("fit the model before predicting")
        return self._terms(bits, counts) @ self._coef


class SurrogateSearch(Algorithm):
    """Surrogate-assisted search over design genomes.

    The first generation is ``n_initial`` random unseen designs. Every later one breeds
    ``pool`` × ``pop_size`` candidates from the non-dominated designs found so far (random
    parents, the configured crossover and mutation; duplicates by design key, designs the run
    evaluated rejected), fits a :class:`QuadraticModel` to all the run's valid evaluations and
    evaluates the ``pop_size`` candidates that rank best on its predictions. ``self.pop`` is
    the non-dominated archive.

    Parameters
    ----------
    pop_size : int
        Designs evaluated per generation.
    sampling, crossover, mutation
        pymoo binary operators (see :func:`grammar_evo.search.operators.make_operators`).
    eliminate_duplicates : DuplicateElimination
        By design key, rejecting designs the run evaluated.
    evaluations : Evaluations
        The run's decoding memo: candidates' features come from their decodings.
    pool : int
        Candidates screened per evaluated design.
    n_initial : int, optional
        Random designs of the first generation (default ``4 × pop_size``).
    """

    def __init__(
        self,
        pop_size: int,
        sampling,
        crossover,
        mutation,
        eliminate_duplicates: DuplicateElimination,
        evaluations,
        pool: int = 20,
        n_initial: int | None = None,
        explore: float = 0.5,
        **kwargs,
    ):
        super().__init__(**kwargs)
        self.pop_size = pop_size
        self.sampling = sampling
        self.eliminate_duplicates = eliminate_duplicates
        self.evaluations = evaluations
        self.pool = pool
        self.n_initial = n_initial or 4 * pop_size
        self.explore = explore
        self.mating = Mating(
            RandomSelection(), crossover, mutation, eliminate_duplicates=eliminate_duplicates
        )
        self.found = Population.empty()
        self.candidates = Population.empty()

    def _random(self, n: int, n_max_iterations: int = 100) -> Population:
        off = Population.empty()
        for _ in range(n_max_iterations):
            new = self.sampling(self.problem, n - len(off), random_state=self.random_state)
            new = self.eliminate_duplicates.do(new, off)
            off = Population.merge(off, new[: n - len(off)])
            if len(off) >= n:
                break
        return off

    def _initialize_infill(self):
        return self._random(self.n_initial)

    def _features(self, pop: Population) -> tuple[np.ndarray, np.ndarray]:
        return design_features(self.evaluations, pop)

    def _infill(self):
        n = self.pool * self.pop_size
        n_bred = int(round((1.0 - self.explore) * n))
        parents = self.pop if len(self.pop) >= 2 else Population.merge(self.pop, self.found)
        fresh = (
            self.mating.do(
                self.problem, parents, n_bred, algorithm=self, random_state=self.random_state
            )
            if n_bred
            else Population.empty()
        )
        fresh = Population.merge(fresh, self._random(n - len(fresh)))
        # the screened pool accumulates: every candidate not yet evaluated stays in the running
        self.candidates = Population.merge(
            self.candidates, self.eliminate_duplicates.do(fresh, self.candidates)
        )
        if len(self.candidates) == 0:
            self.termination.force_termination = True
            return None
        feasible = self.found[self.found.get("feas")]
        if len(self.candidates) <= self.pop_size or len(feasible) < 2:
            chosen = np.arange(min(self.pop_size, len(self.candidates)))
        else:
            target = model_target(feasible.get("F"))
            bits, counts = self._features(feasible)
            model = QuadraticModel(self.problem.n_var).fit(bits, counts, target)
            predicted = model.predict(*self._features(self.candidates))
            screened = Population.new(
                X=self.candidates.get("X"), F=predicted, index=np.arange(len(self.candidates))
            )
            survivors = RankAndCrowding().do(
                self.problem, screened, n_survive=self.pop_size, random_state=self.random_state
            )
            chosen = survivors.get("index").astype(int)
        infill, self.candidates = take(self.candidates, chosen)
        return infill

    def _initialize_advance(self, infills=None, **kwargs):
        self._advance(infills)

    def _advance(self, infills=None, **kwargs):
        self.found = Population.merge(self.found, infills)
        self.pop = evaluated_front(self.found)
