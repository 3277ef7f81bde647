"""Pareto and α-Pareto filters on small tables worked by hand."""

import numpy as np
import pytest

from grammar_evo.design.pareto import (
    alpha_pareto_mask,
    non_dominated_mask,
    normalise_by_front,
    normalise_by_max,
)


def test_non_dominated_by_hand():
    F = [[1, 5], [2, 2], [5, 1], [3, 3], [2, 2], [6, 6]]
    # (3,3) is dominated by (2,2); (6,6) by all; the two (2,2) tie and both stay
    assert non_dominated_mask(F).tolist() == [True, True, True, False, True, False]


def test_alpha_pareto_admits_near_designs():
    F = [[1.0, 1.0], [1.02, 1.03], [1.2, 1.2], [0.5, 3.0]]
    # alpha = 1: only (1, 1) and (0.5, 3) are non-dominated
    assert alpha_pareto_mask(F, 1.0).tolist() == [True, False, False, True]
    # alpha = 0.95: (1, 1) does not 0.95-dominate (1.02, 1.03): 1 > 0.95*1.02 = 0.969
    # but it does 0.95-dominate (1.2, 1.2): 1 <= 1.14 in both
    assert alpha_pareto_mask(F, 0.95).tolist() == [True, True, False, True]


def test_alpha_one_equals_plain_front_on_random_tables():
    rng = np.random.default_rng(1)
    for _ in range(20):
        F = rng.random((30, 3))
        plain = [
            not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(30))
            for i in range(30)
        ]
        assert alpha_pareto_mask(F, 1.0).tolist() == plain
        # a smaller alpha never removes a design from the front
        assert np.all(alpha_pareto_mask(F, 0.9) >= alpha_pareto_mask(F, 1.0))


def test_normalisations():
    F = np.array([[2.0, 10.0], [4.0, 5.0]])
    assert normalise_by_max(F).tolist() == [[0.5, 1.0], [1.0, 0.5]]
    assert normalise_by_front(F, [2, 5], [4, 10]).tolist() == [[0, 1], [1, 0]]
    with pytest.raises(ValueError, match="positive maxima"):
        normalise_by_max([[0.0, 1.0]])
    with pytest.raises(ValueError, match="alpha"):
        alpha_pareto_mask(F, 1.5)
