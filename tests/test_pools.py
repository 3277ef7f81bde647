"""The screening searches' shared bookkeeping (grammar_evo/search/pools.py), by hand."""

import numpy as np
from pymoo.core.population import Population

from grammar_evo.search.pools import evaluated_front, model_target, most_promising, take


def test_take_moves_the_chosen_out_of_the_pool():
    pool = Population.new(X=np.array([[0, 0], [0, 1], [1, 0], [1, 1]], dtype=bool))
    infill, rest = take(pool, np.array([1, 3]))
    assert infill.get("X").tolist() == [[False, True], [True, True]]
    assert rest.get("X").tolist() == [[False, False], [True, False]]
    assert len(pool) == 4  # the caller's pool is not edited


def test_evaluated_front_keeps_the_feasible_non_dominated():
    F = np.array([[1.0, 4.0], [2.0, 2.0], [3.0, 3.0], [0.5, 0.5]])
    cv = np.array([[0.0], [0.0], [0.0], [1.0]])  # the last design is infeasible
    found = Population.new(X=np.zeros((4, 2), dtype=bool), F=F, CV=cv)
    front = evaluated_front(found)
    # (0.5, 0.5) dominates all but is infeasible; (3, 3) is dominated by (2, 2)
    assert sorted(map(tuple, front.get("F"))) == [(1.0, 4.0), (2.0, 2.0)]


def test_evaluated_front_of_nothing_feasible_is_everything():
    found = Population.new(X=np.zeros((2, 1), dtype=bool), F=np.ones((2, 2)), CV=np.ones((2, 1)))
    assert len(evaluated_front(found)) == 2


def test_model_target_takes_logs_only_of_positive_objectives():
    F = np.array([[1.0, np.e], [np.e**2, 1.0]])
    assert np.allclose(model_target(F), [[0.0, 1.0], [2.0, 0.0]])
    G = np.array([[0.0, 2.0], [1.0, -1.0]])  # a zero or negative value: left as it is
    assert np.array_equal(model_target(G), G)


def test_most_promising_keeps_the_highest_scores_in_pool_order():
    pool = Population.new(X=np.arange(5)[:, None] * np.ones((1, 1)))
    kept = most_promising(pool, np.array([0.2, 0.9, 0.2, 0.5, 0.1]), 3)
    # 0.9 (index 1), 0.5 (index 3), and of the tied 0.2s the earlier (index 0), in pool order
    assert kept.get("X")[:, 0].tolist() == [0.0, 1.0, 3.0]
    assert most_promising(pool, np.zeros(5), 9) is pool  # under the limit: unchanged
