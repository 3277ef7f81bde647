"""Surrogate-assisted search: the quadratic model, the descriptors, and whole runs."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import combinations

import numpy as np
import pytest

from grammar_evo.config import parse_config
from grammar_evo.design.registry import get_problem
from grammar_evo.errors import ConfigError
from grammar_evo.evaluators import PillowEvaluator, pillow_config
from grammar_evo.evaluators.descriptors import FEATURE_NAMES, mesh_features
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.primitives import grid, pole_disc
from grammar_evo.search import run_search
from grammar_evo.search.store import read_table
from grammar_evo.search.surrogate import QuadraticModel


class TestQuadraticModel:
    def test_recovers_an_exact_quadratic(self):
        # objectives built from the model's own kinds of terms are fitted exactly and
        # predicted exactly on designs it never saw
        rng = np.random.default_rng(0)
        n_bits, n_counts = 6, 3
        bits = rng.integers(0, 2, (200, n_bits)).astype(bool)
        counts = rng.integers(0, 20, (200, n_counts)).astype(float)

        def truth(b, c):
            b = b.astype(float)
            pairs = sum(
                (i + 1) * 0.1 * b[:, i] * b[:, j] for i, j in combinations(range(n_bits), 2)
            )
            return np.column_stack(
                [
                    3.0 + b @ np.arange(n_bits) + pairs + 0.5 * c[:, 0] - 0.02 * c[:, 1] * c[:, 2],
                    -1.0 + 2.0 * b[:, 0] * b[:, 5] + 0.01 * c[:, 0] ** 2,
                ]
            )

        seen, new = slice(0, 150), slice(150, None)
        model = QuadraticModel(n_bits).fit(
            bits[seen], counts[seen], truth(bits[seen], counts[seen])
        )
        np.testing.assert_allclose(
            model.predict(bits[new], counts[new]),
            truth(bits[new], counts[new]),
            rtol=1e-8,
            atol=1e-8,
        )

    def test_constant_counts_and_predicting_unfitted(self):
        model = QuadraticModel(2)
        with pytest.raises(RuntimeError, match="fit"):
            model.predict(np.zeros((1, 2)), np.zeros((1, 1)))
        bits = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=bool)
        model.fit(bits, np.ones((4, 1)), np.array([[1.0], [2.0], [3.0], [6.0]]))
        # 1 + x0 + 2 x1 + 2 x0 x1, whatever the constant count does
        np.testing.assert_allclose(model.predict(bits, np.ones((4, 1))).ravel(), [1, 2, 3, 6])


class TestFeatures:
    def test_counts_of_a_grid_by_hand(self):
        # a 3 x 2 grid: 12 vertices, 6 faces, 3 + 2 strips, its 4 corners singular (boundary
        # valence 2), 10 boundary vertices; 500 faces want d = round(sqrt(500 / 6)) = 9
        assert len(FEATURE_NAMES) == 8
        assert mesh_features(grid(3, 2)) == (12, 6, 5, 4, 0, 10, 0, 0)
        assert mesh_features(grid(3, 2), 500) == (12, 6, 5, 4, 0, 10, 9, 486)

    def test_pole_disc_and_the_evaluator_descriptors(self):
        # four pseudo-quads around the pole 0: 5 vertices, 4 radial strips and the ring, the
        # pole its one singularity (a rim vertex of valence 3 is regular), 4 on the boundary
        disc = pole_disc(4, 3.0)
        assert mesh_features(disc) == (5, 4, 5, 1, 1, 4, 0, 0)
        # the evaluator densifies towards its own target: 200 faces over 4 give d = 7
        evaluator = PillowEvaluator(pillow_config(target_faces=200))
        assert evaluator.descriptors(disc) == (5, 4, 5, 1, 1, 4, 7, 4 * 7 * 7)


@dataclass(frozen=True)
class CountingEvaluator:
    """Wraps an evaluator and keeps the key of every mesh it evaluates (serial runs only)."""

    inner: object
    keys: list = field(default_factory=list)

    def evaluate(self, mesh):
        self.keys.append(canonical_key(mesh))
        return self.inner.evaluate(mesh)


def toy_config(tmp_path, algorithm, termination, name="s"):
    return parse_config(
        {
            "name": name,
            "seed": 3,
            "output": str(tmp_path / name),
            "problem": {"name": "toy", "params": {"teeth": 5}},
            "algorithm": algorithm,
            "termination": termination,
            "executor": {"kind": "serial"},
        }
    )


class TestRuns:
    @pytest.mark.slow
    def test_evaluates_unseen_designs_only_and_is_deterministic(self, tmp_path):
        algorithm = {"name": "surrogate", "pop_size": 4, "pool": 6, "n_initial": 6}
        config = toy_config(tmp_path, algorithm, {"unique_evaluations": 20})
        toy = get_problem("toy", teeth=5)
        counted = CountingEvaluator(toy.evaluator)
        first = run_search(config, problem=replace(toy, evaluator=counted))
        # counted outside the search: each mesh the evaluator saw is a new design, and the
        # search stops at the end of the generation (4 designs) that reaches 20
        assert len(counted.keys) == len(set(counted.keys)) == first.unique_designs
        assert 20 <= first.unique_designs < 20 + 4
        designs = read_table(first.run_dir, "designs")
        assert designs["key"].is_unique and set(designs["key"]) == set(counted.keys)
        again = run_search(toy_config(tmp_path, algorithm, {"unique_evaluations": 20}, "s2"))
        assert list(read_table(again.run_dir, "designs")["key"]) == list(designs["key"])

    def test_surrogate_keys_are_refused_elsewhere(self, tmp_path):
        with pytest.raises(ConfigError, match="pool applies only to surrogate"):
            toy_config(tmp_path, {"name": "nsga2", "pool": 5}, {"generations": 2})
        with pytest.raises(ConfigError, match="n_initial must be an integer >= 2"):
            toy_config(tmp_path, {"name": "surrogate", "n_initial": 1}, {"generations": 2})
