"""Surrogate models (ridge and kernel by leave-one-out) and the screening wrapper."""

from __future__ import annotations

from itertools import combinations, pairwise, product

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.duplicate import DuplicateElimination
from pymoo.core.problem import Problem
from pymoo.operators.crossover.ux import UniformCrossover
from pymoo.operators.mutation.bitflip import BitflipMutation
from pymoo.operators.sampling.rnd import BinaryRandomSampling
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from grammar_evo.config import parse_config
from grammar_evo.errors import ConfigError
from grammar_evo.search.models import (
    PENALTIES,
    fit_kernel,
    fit_ridge,
    fit_surrogate,
    loo_penalty,
    quadratic_terms,
)
from grammar_evo.search.screening import Screened, believer_batch


def random_bits(n: int, g: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 2, (n, g)).astype(bool)


class TestRidge:
    def test_recovers_a_quadratic_in_bits_and_counts(self):
        # a target made of the model's own kinds of terms, no noise: leave-one-out error is
        # smallest at the smallest penalty and unseen designs are predicted almost exactly
        bits = random_bits(300, 6)
        counts = np.random.default_rng(1).integers(0, 20, (300, 2)).astype(float)
        b = bits.astype(float)
        y = 2.0 + b @ np.arange(1, 7) + 3.0 * b[:, 0] * b[:, 4] + 0.5 * counts[:, 0]
        y = y - 0.05 * counts[:, 0] * counts[:, 1]
        fit = fit_ridge(bits[:200], counts[:200], y[:200, None])
        np.testing.assert_allclose(fit.predict(bits[200:], counts[200:])[:, 0], y[200:], atol=1e-2)
        assert fit.loo_rmse[0] < 1e-2

    def test_pure_noise_is_shrunk_to_the_mean(self):
        bits = random_bits(60, 8, seed=2)
        noise = np.random.default_rng(3).normal(size=(60, 1))
        fit = fit_ridge(bits, np.zeros((60, 1)), noise)
        spread = np.std(fit.predict(bits, np.zeros((60, 1))))
        assert spread < 0.5 * np.std(noise)  # an unpenalised fit of 36 terms would follow it

    def test_fewer_designs_than_terms(self):
        # 9 designs, 1 + 8 + 28 terms: least squares is undetermined, ridge still fits
        bits = random_bits(9, 8, seed=4)
        y = bits.astype(float) @ np.ones(8)
        fit = fit_ridge(bits, np.zeros((9, 0)), y[:, None])
        assert np.all(np.isfinite(fit.predict(random_bits(5, 8, 5), np.zeros((5, 0)))))

    def test_leave_one_out_error_equals_refitting_without_each_design(self):
        # the closed form against n explicit refits (intercept unpenalised, ridge on the rest)
        rng = np.random.default_rng(6)
        T = rng.normal(size=(25, 5))
        T -= T.mean(axis=0)
        y = T @ rng.normal(size=5) + rng.normal(scale=0.5, size=25)
        y -= y.mean()
        U, s, _ = np.linalg.svd(T, full_matrices=False)
        lam, mse = loo_penalty(U, s, y)
        A = np.hstack([np.ones((25, 1)), T])
        penalty = np.diag([0.0] + [lam] * 5)
        errors = []
        for i in range(25):
            rest = np.arange(25) != i
            beta = np.linalg.solve(A[rest].T @ A[rest] + penalty, A[rest].T @ y[rest])
            errors.append(y[i] - A[i] @ beta)
        assert mse == pytest.approx(np.mean(np.square(errors)), rel=1e-8)
        assert lam in [p * np.mean(s**2) for p in PENALTIES]

    def test_terms_by_hand(self):
        # bits (1, 0, 1), counts (2, 3): bits, pairs 01 02 12, counts, squares and product
        t = quadratic_terms(np.array([[1, 0, 1]], dtype=bool), np.array([[2.0, 3.0]]))
        assert t.tolist() == [[1, 0, 1, 0, 1, 0, 2, 3, 4, 6, 9]]

    def test_too_few_designs(self):
        with pytest.raises(ValueError, match="at least two"):
            fit_ridge(random_bits(1, 3), np.zeros((1, 1)), np.zeros((1, 1)))


class TestKernel:
    def test_learns_the_number_of_groups_kept(self):
        # a function of Hamming position, not a low-order polynomial of counts: from 150
        # designs the kernel model predicts unseen ones within a quarter of a gene
        bits = random_bits(250, 8, seed=7)
        y = np.sqrt(1.0 + bits.sum(axis=1))[:, None]
        fit = fit_kernel(bits[:150], np.zeros((150, 1)), y[:150])
        error = fit.predict(bits[150:], np.zeros((100, 1))) - y[150:]
        assert np.sqrt(np.mean(error**2)) < 0.05
        assert fit.loo_rmse[0] < 0.05

    def test_the_better_model_per_objective(self):
        # objective 0 is an exact quadratic (ridge), objective 1 a narrow bump at one genome
        # that no quadratic reaches but a Gaussian kernel does
        bits = np.array(list(product((0, 1), repeat=6)), dtype=bool)
        b = bits.astype(float)
        y0 = b[:, 0] * b[:, 1] + b[:, 2]
        y1 = np.exp(-4.0 * np.abs(b - 1.0).sum(axis=1))
        model = fit_surrogate(bits, np.zeros((64, 1)), np.column_stack([y0, y1]))
        assert model.choice.tolist() == [0, 1]
        errors = np.stack([m.loo_rmse for m in model.models])
        assert model.loo_rmse.tolist() == errors.min(axis=0).tolist()
        # each column comes from its own model
        predicted = model.predict(bits, np.zeros((64, 1)))
        np.testing.assert_array_equal(
            predicted[:, 0], model.models[0].predict(bits, np.zeros((64, 1)))[:, 0]
        )
        np.testing.assert_array_equal(
            predicted[:, 1], model.models[1].predict(bits, np.zeros((64, 1)))[:, 1]
        )


class TestBeliever:
    def test_batch_spreads_along_the_predicted_front(self):
        # c0 and c1 predicted equal, c2 elsewhere on the front: after c0, c1 is dominated by
        # c0 with probability 1/4 (equal means), c2 with probability 0, so c2 comes second
        mean = np.array([[0.0, 5.0], [0.0, 5.0], [5.0, 0.0], [9.0, 9.0]])
        chosen = believer_batch(mean, np.array([1e-3, 1e-3]), np.array([[8.0, 8.0]]), 3)
        assert chosen.tolist() == [0, 2, 1]

    def test_dominated_candidates_come_last(self):
        mean = np.array([[2.0, 2.0], [0.5, 3.0]])
        chosen = believer_batch(mean, np.array([0.01, 0.01]), np.array([[1.0, 1.0]]), 2)
        assert chosen.tolist() == [1, 0]


class Knapsack(Problem):
    """Two objectives linear in 10 bits (minimised, both positive): the value left out and
    the weight taken; every evaluated genome is recorded."""

    def __init__(self):
        super().__init__(n_var=10, n_obj=2, n_ieq_constr=1, xl=0, xu=1, vtype=bool)
        rng = np.random.default_rng(11)
        self.value, self.weight = rng.uniform(1, 10, 10), rng.uniform(1, 10, 10)
        self.seen: set[tuple[bool, ...]] = set()

    def objectives(self, X):
        X = np.asarray(X, dtype=float)
        return np.column_stack([1.0 + (1.0 - X) @ self.value, 1.0 + X @ self.weight])

    def _evaluate(self, X, out, *args, **kwargs):
        self.seen.update(tuple(bool(v) for v in row) for row in np.asarray(X))
        out["F"] = self.objectives(X)
        out["G"] = np.zeros((len(X), 1))


class Unseen(DuplicateElimination):
    """Genomes compared as tuples; genomes the problem has evaluated are duplicates."""

    def __init__(self, problem: Knapsack):
        super().__init__()
        self.problem = problem

    def _do(self, pop, other, is_duplicate):
        rows = [tuple(bool(v) for v in x) for x in pop.get("X")]
        known = self.problem.seen | (
            {tuple(bool(v) for v in x) for x in other.get("X")} if other is not None else set()
        )
        first: set = set()
        for i, row in enumerate(rows):
            is_duplicate[i] = row in known or (other is None and row in first)
            first.add(row)
        return is_duplicate


class NoFeatures:
    def decode(self, genome):
        return type("D", (), {"features": ()})()


def screened_run(seed: int, budget: int = 100, **bounds) -> tuple[Knapsack, list]:
    problem = Knapsack()
    inner = NSGA2(
        pop_size=10,
        sampling=BinaryRandomSampling(),
        crossover=UniformCrossover(),
        mutation=BitflipMutation(),
        eliminate_duplicates=Unseen(problem),
    )
    algorithm = Screened(
        inner, BinaryRandomSampling(), Unseen(problem), NoFeatures(), pop_size=10, pool=5, **bounds
    )
    algorithm.setup(problem, seed=seed, termination=("n_eval", budget))
    order = []
    pools = []
    while algorithm.has_next():
        pop = algorithm.ask()
        algorithm.evaluator.eval(problem, pop, algorithm=algorithm)
        algorithm.tell(infills=pop)
        order += [tuple(bool(v) for v in x) for x in pop.get("X")]
        pools.append(len(algorithm.candidates))
    problem.pools = pools
    return problem, order


class TestScreenedNSGA2:
    def test_finds_the_exact_front_of_a_toy_problem(self):
        # brute force over the 1 024 genomes gives the exact front (48 genomes); within 150
        # evaluations the screened NSGA-II finds at least 90 % of it, where random search
        # would expect about 15 %
        problem = Knapsack()
        every = np.array(list(product((False, True), repeat=10)))
        F = problem.objectives(every)
        nd = NonDominatedSorting().do(F, only_non_dominated_front=True)
        front = {tuple(bool(v) for v in x) for x in every[nd]}
        found, order = screened_run(seed=1, budget=150)
        assert len(order) <= 160 and len(set(order)) == len(order)  # no design evaluated twice
        assert len(front & set(order)) >= 0.9 * len(front)
        assert order[0] == (True,) * 10  # the supermesh (every gene set) comes first

    def test_deterministic_for_a_seed(self):
        assert screened_run(seed=3, budget=40)[1] == screened_run(seed=3, budget=40)[1]

    def test_the_pool_stays_within_its_limit(self):
        # unbounded, the pool of this run grows past 60 candidates; bounded at 30 it never
        # holds more after a generation, and the run still finds 90 % of the exact front
        assert max(screened_run(seed=1, budget=150)[0].pools) > 60
        problem, order = screened_run(seed=1, budget=150, pool_limit=30)
        assert max(problem.pools) <= 30
        every = np.array(list(product((False, True), repeat=10)))
        nd = NonDominatedSorting().do(problem.objectives(every), only_non_dominated_front=True)
        front = {tuple(bool(v) for v in x) for x in every[nd]}
        assert len(front & set(order)) >= 0.9 * len(front)

    @pytest.mark.slow
    def test_refits_every_generation_then_after_growth(self, monkeypatch):
        import grammar_evo.search.screening as screening

        sizes = []

        def recording(bits, counts, target):
            sizes.append(len(bits))
            return fit_surrogate(bits, counts, target)

        monkeypatch.setattr(screening, "fit_surrogate", recording)
        screened_run(seed=2, budget=300, exact_refit=40)
        small = [n for n in sizes if n <= 40]
        assert small == sorted(set(small)) and len(small) >= 2  # every generation up to 40
        large = [n for n in sizes if n > 40]
        assert large and all(b >= 1.05 * a for a, b in pairwise([small[-1], *large]))
        # without the bound, every generation refits (10 new designs each, 5 % of 200)
        sizes.clear()
        screened_run(seed=2, budget=300)
        assert len(sizes) > len(small) + len(large)


class TestConfig:
    def test_screen_keys(self):
        base = {"problem": {"name": "toy"}, "output": "/tmp/x", "termination": {"generations": 1}}
        config = parse_config(
            base | {"algorithm": {"name": "nsga2", "screen": True, "pool": 5, "neighbours": False}}
        )
        assert (config.algorithm.screen, config.algorithm.pool) == (True, 5)
        assert config.algorithm.neighbours is False
        with pytest.raises(ConfigError, match="pool applies only"):
            parse_config(base | {"algorithm": {"name": "nsga2", "pool": 5}})
        with pytest.raises(ConfigError, match="neighbours applies only with screen"):
            parse_config(base | {"algorithm": {"name": "nsga2", "neighbours": True}})
        with pytest.raises(ConfigError, match="screen applies only"):
            parse_config(base | {"algorithm": {"name": "random", "screen": True}})


def test_pairs_are_all_pairs():
    # quadratic_terms' pair block is every unordered pair once, in order
    bits = np.eye(4, dtype=bool)[[0]] | np.eye(4, dtype=bool)[[2]]
    pairs = quadratic_terms(bits, np.zeros((1, 0)))[0, 4:]
    assert pairs.tolist() == [float(i == 0 and j == 2) for i, j in combinations(range(4), 2)]


def test_make_algorithm_wraps_the_configured_engine():
    from grammar_evo.design.registry import get_problem
    from grammar_evo.search.algorithms import make_algorithm
    from grammar_evo.search.operators import make_operators
    from grammar_evo.search.problem import DesignSearchProblem

    base = {"problem": {"name": "toy"}, "output": "/tmp/x", "termination": {"generations": 1}}
    config = parse_config(base | {"algorithm": {"name": "smsemoa", "screen": True, "pool": 4}})
    problem = DesignSearchProblem(get_problem("toy"))
    ops = make_operators(config.operators, problem.n_var)
    algorithm = make_algorithm(config.algorithm, ops, problem)
    assert isinstance(algorithm, Screened) and type(algorithm.inner).__name__ == "SMSEMOA"
    assert (algorithm.pool, algorithm.pop_size) == (4, config.algorithm.pop_size)


@pytest.mark.slow
def test_a_screened_run_through_the_runner(tmp_path):
    # the toy space's 4 designs are found, each evaluated once, and the same seed stores the
    # same designs in the same order
    from grammar_evo.search import run_search
    from grammar_evo.search.store import read_table

    orders = []
    for run in ("a", "b"):
        config = parse_config(
            {
                "problem": {"name": "toy"},
                "output": str(tmp_path / run),
                "executor": {"kind": "serial"},
                "algorithm": {"pop_size": 2, "screen": True, "pool": 3},
                "termination": {"generations": 6},
            }
        )
        result = run_search(config)
        designs = read_table(tmp_path / run, "designs").sort_values("eval_order")
        orders.append(list(designs["design"]))
    assert result.unique_designs == 4 and len(set(orders[0])) == 4
    assert orders[0] == orders[1]
