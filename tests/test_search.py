"""The pymoo side of the search: a binary constrained Problem, key-based duplicates, binary
operators, and one evaluation per unique design, also under plain ``pymoo.optimize.minimize``."""

from dataclasses import dataclass, field
from itertools import product

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population
from pymoo.optimize import minimize

from grammar_evo.config import OperatorsConfig
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import decode
from grammar_evo.search import (
    INVALID_OBJECTIVE,
    DesignSearchProblem,
    Evaluations,
    KeyDuplicateElimination,
    make_operators,
)


@dataclass(frozen=True)
class Counting:
    """Wraps an evaluator and counts its calls (in this process)."""

    inner: object
    calls: list = field(default_factory=list)

    def evaluate(self, mesh):
        self.calls.append(mesh.n_faces)
        return self.inner.evaluate(mesh)


def toy_genomes(problem):
    """Every genome of a toy space grouped by what decode gives: key -> genomes, reason ->
    genomes."""
    by_key, by_reason = {}, {}
    for bits in product([False, True], repeat=problem.space.n_genes):
        d = decode(problem.space, bits)
        (by_key.setdefault(d.key, []) if d.key else by_reason.setdefault(d.reason, [])).append(bits)
    return by_key, by_reason


def test_problem_is_binary_with_one_constraint():
    p = DesignSearchProblem(get_problem("toy"))
    assert p.n_var == 10 and p.n_obj == 3 and p.n_ieq_constr == 1
    assert p.vtype is bool and np.all(p.xl == 0) and np.all(p.xu == 1)
    assert DesignSearchProblem(get_problem("toy"), constrained=False).n_ieq_constr == 0


@pytest.mark.slow
def test_invalid_designs_get_the_constraint_and_the_penalty():
    toy = get_problem("toy", reject_faces=1)
    by_key, by_reason = toy_genomes(toy)
    full = (True,) * 10
    one_face = next(g[0] for k, g in by_key.items() if decode(toy.space, g[0]).mesh.n_faces == 1)
    empty = by_reason["invalid mesh: empty mesh: every face was deleted"][0]
    p = DesignSearchProblem(toy)
    out = p.evaluate(np.array([full, one_face, empty]), return_as_dictionary=True)
    # the full plus: 5 faces, 12 boundary singularities, edges of total length 24 (by hand)
    assert out["F"][0] == pytest.approx([5.0, 12.0, 1 / 24])
    assert out["G"][:, 0].tolist() == [0.0, 1.0, 1.0]
    assert np.all(out["F"][1:] == INVALID_OBJECTIVE)
    # the evaluator's reason is kept with the design
    record = p.evaluations.cache[decode(toy.space, one_face).key]
    assert not record.valid and record.reason == "rejected: 1 faces"


def test_real_valued_genomes_are_refused():
    p = DesignSearchProblem(get_problem("toy"))
    with pytest.raises(TypeError, match="binary operators"):
        p.evaluate(np.full((1, 10), 0.3))
    # pymoo's own defaults are real-valued: they are caught, not silently rounded
    with pytest.raises(TypeError, match="binary operators"):
        minimize(p, NSGA2(pop_size=6), ("n_gen", 2), seed=1)
    # exact 0/1 floats are genomes all the same
    out = p.evaluate(np.ones((1, 10)), return_as_dictionary=True)
    assert out["G"][0, 0] == 0.0


def test_minimize_evaluates_each_design_once():
    toy = get_problem("toy", teeth=3)
    counting = Counting(toy.evaluator)
    problem = DesignProblem("counted", toy.space, counting, toy.objectives)
    p = DesignSearchProblem(problem)
    ops = make_operators(OperatorsConfig(), toy.space.n_genes)
    # pymoo's genome-based duplicate elimination: many genomes per design reach the problem
    algorithm = NSGA2(
        pop_size=10, sampling=ops.sampling, crossover=ops.crossover, mutation=ops.mutation
    )
    res = minimize(p, algorithm, ("n_gen", 8), seed=3)
    assert len(counting.calls) == len(p.evaluations.cache) == p.evaluations.n_unique
    assert res.algorithm.evaluator.n_eval > len(counting.calls)
    assert res.X.dtype == bool


def test_minimize_with_key_duplicates_proposes_only_unseen_designs():
    toy = get_problem("toy", teeth=3)
    p = DesignSearchProblem(toy)
    ops = make_operators(OperatorsConfig(), toy.space.n_genes)
    algorithm = NSGA2(
        pop_size=6,
        sampling=ops.sampling,
        crossover=ops.crossover,
        mutation=ops.mutation,
        eliminate_duplicates=KeyDuplicateElimination(p.evaluations),
    )
    res = minimize(p, algorithm, ("n_gen", 3), seed=2)
    # every individual pymoo evaluated was a new design or a new invalid reason
    ev = p.evaluations
    assert res.algorithm.evaluator.n_eval == ev.n_unique + len(ev.run_reasons)


@pytest.mark.slow
def test_key_duplicates():
    toy = get_problem("toy")
    by_key, by_reason = toy_genomes(toy)
    (_, same), (_, other) = list(by_key.items())[:2]
    reason_genomes = next(g for g in by_reason.values() if len(g) >= 2)
    genomes = [same[0], same[1], reason_genomes[0], reason_genomes[1], other[0]]
    evaluations = Evaluations(toy)
    pop = Population.new(X=np.array(genomes))
    kept = KeyDuplicateElimination(evaluations).do(pop)
    assert kept.get("X").tolist() == [list(same[0]), list(reason_genomes[0]), list(other[0])]
    # against another population: same[1] is the design of same[0]
    kept = KeyDuplicateElimination(evaluations).do(
        Population.new(X=np.array([same[1]])), Population.new(X=np.array([same[0]]))
    )
    assert len(kept) == 0
    # once the run has evaluated a design, it is rejected, unless told otherwise
    evaluations.evaluate([same[2], reason_genomes[2]], generation=1)
    pop = Population.new(X=np.array([same[3], reason_genomes[3], other[1]]))
    assert KeyDuplicateElimination(evaluations).do(pop).get("X").tolist() == [list(other[1])]
    assert len(KeyDuplicateElimination(evaluations, reject_evaluated=False).do(pop)) == 3


def two_point(a, b, child):
    """Whether ``child`` is ``a`` with one contiguous segment of ``b``'s genes."""
    n = len(a)
    return any(
        np.array_equal(child, np.r_[a[:i], b[i:j], a[j:]])
        for i in range(n)
        for j in range(i, n + 1)
    )


def half_uniform(a, b, child):
    """Whether ``child`` is ``a`` with exactly half (rounded up) of the genes where ``a`` and
    ``b`` differ taken from ``b``."""
    return np.sum(child != a) == -(-np.sum(a != b) // 2)


@pytest.mark.parametrize("crossover", ["uniform", "two_point", "hux"])
def test_each_crossover_exchanges_parent_genes_its_own_way(crossover):
    p = DesignSearchProblem(get_problem("toy"))
    ops = make_operators(OperatorsConfig(crossover=crossover, crossover_prob=1.0), 10)
    rng = np.random.default_rng(0)
    pop = ops.sampling(p, 200, random_state=rng)
    assert pop.get("X").dtype == bool
    parents = np.arange(200).reshape(100, 2)
    X = ops.crossover(p, pop, parents, random_state=rng).get("X")
    assert X.dtype == bool and X.shape == (200, 10)
    P = pop.get("X")
    a, b = P[parents[:, 0]], P[parents[:, 1]]
    first, second = X[:100], X[100:]  # pymoo: the first children of all matings, then the second
    # the two children of a mating share out their parents' genes: nothing is invented
    assert np.all(((first == a) & (second == b)) | ((first == b) & (second == a)))
    assert np.any(first != a)  # with probability 1 the parents do cross
    # the rule of each operator, checked on every mating, and missed by the other rules
    rules = {"two_point": two_point, "hux": half_uniform}
    for name, rule in rules.items():
        holds = [rule(a[i], b[i], first[i]) for i in range(100)]
        assert all(holds) if name == crossover else not all(holds), name


def test_mutation_flips_one_gene_in_ten_by_default():
    p = DesignSearchProblem(get_problem("toy"))
    ops = make_operators(OperatorsConfig(), 10)
    X = np.zeros((400, 10), dtype=bool)
    flipped = ops.mutation(p, Population.new(X=X), random_state=np.random.default_rng(4)).get("X")
    assert flipped.dtype == bool
    # 4000 genes at 1/10: 400 flips expected, sd 19; a genome-wide or per-genome rule is far off
    assert 320 < flipped.sum() < 480


def test_mutation_probability_is_per_gene():
    ops = make_operators(OperatorsConfig(mutation_prob=1.0), 6)
    p = DesignSearchProblem(get_problem("toy"))
    X = np.zeros((3, 10), dtype=bool)
    # every gene flips with probability 1
    assert (
        ops.mutation(p, Population.new(X=X), random_state=np.random.default_rng(1)).get("X").all()
    )
