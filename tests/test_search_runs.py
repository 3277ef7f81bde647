"""Whole searches on the toy problem: terminations, exhaustion of small spaces, invalid designs,
every algorithm, the stored record, and identical results on serial and process executors."""

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
import pytest

from grammar_evo.config import parse_config
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import decode, parse_genome
from grammar_evo.errors import ConfigError
from grammar_evo.search import run_search
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.executors import ProcessExecutor, SerialExecutor
from grammar_evo.search.store import read_table, store_contents


def toy_config(tmp_path, params=None, algorithm=None, termination=None, seed=1, name="t"):
    return parse_config(
        {
            "name": name,
            "seed": seed,
            "output": str(tmp_path / name),
            "problem": {"name": "toy", "params": params if params is not None else {"teeth": 4}},
            # MOEA/D's population is its reference directions
            "algorithm": {
                **({} if (algorithm or {}).get("name") == "moead" else {"pop_size": 6}),
                **(algorithm or {}),
            },
            "termination": termination or {"generations": 5},
            "executor": {"kind": "serial"},
        }
    )


def non_dominated(F):
    """Indices of the rows of F that no other row dominates (minimisation), by brute force."""
    return [i for i, f in enumerate(F) if not any(np.all(g <= f) and np.any(g < f) for g in F)]


@pytest.mark.slow
def test_a_small_space_runs_out_cleanly(tmp_path):
    config = toy_config(tmp_path, params={}, termination={"generations": 50})
    r = run_search(config)
    assert r.status == "exhausted" and "no unseen design left" in r.stop_reason
    # the plus space has 4 designs (all decoded independently)
    assert r.unique_designs == len(decode_all(get_problem("toy").space).genomes) == 4
    assert r.generations < 50 and r.evaluator_calls == 4
    run = read_table(r.run_dir, "run").iloc[0]
    assert run["status"] == "exhausted" and run["generations"] == r.generations
    assert len(read_table(r.run_dir, "generations")) == r.generations


@pytest.mark.slow
def test_an_exhausted_search_has_seen_every_design(tmp_path):
    r = run_search(toy_config(tmp_path, params={"teeth": 3}, termination={"generations": 99}))
    assert r.status == "exhausted"
    keys = set(read_table(r.run_dir, "designs")["key"])
    assert keys == set(decode_all(get_problem("toy", teeth=3).space).genomes)


def test_unique_evaluation_termination(tmp_path):
    r = run_search(toy_config(tmp_path, termination={"unique_evaluations": 8}))
    assert r.status == "completed" and r.stop_reason == "8 unique evaluations reached"
    # checked after each generation of at most 6 offspring
    assert 8 <= r.unique_designs < 8 + 6
    assert r.evaluator_calls == r.unique_designs == len(read_table(r.run_dir, "designs"))


def test_generations_and_their_record(tmp_path):
    r = run_search(toy_config(tmp_path, termination={"generations": 4}))
    assert r.status == "completed" and r.generations == 4
    gens = read_table(r.run_dir, "generations")
    designs = read_table(r.run_dir, "designs").set_index("design")
    genomes = read_table(r.run_dir, "genomes").set_index("genome")
    assert gens["generation"].tolist() == [1, 2, 3, 4]
    assert gens["n_eval"].tolist() == np.cumsum(gens["offspring"]).tolist()
    assert r.n_eval == gens["n_eval"].iloc[-1]
    assert gens["unique_designs"].is_monotonic_increasing
    assert gens["unique_designs"].iloc[-1] == r.unique_designs == len(designs)
    toy = get_problem("toy", teeth=4)
    for _, g in gens.iterrows():
        assert len(g["population"]) == len(g["population_genomes"]) <= 6
        for design, genome in zip(g["population"], g["population_genomes"], strict=True):
            stored = genomes.loc[genome, "design"]
            assert stored == design if design is not None else pd.isna(stored)
    # the stored genome of each design decodes to it; first seen in generation 1 to 4
    for key, row in read_table(r.run_dir, "designs").set_index("key").iterrows():
        assert decode(toy.space, parse_genome(row["genome"])).key == key
        assert 1 <= row["generation"] <= 4
    # the last front: the non-dominated valid designs of the whole run, ties kept
    valid = designs[designs["valid"]]
    F = valid[list(toy.objectives)].to_numpy()
    expected = sorted(valid.index[i] for i in non_dominated(F))
    assert gens["front"].iloc[-1] == expected == sorted(r.front)
    assert gens["ideal"].iloc[-1] == pytest.approx(F[non_dominated(F)].min(axis=0).tolist())


@pytest.mark.slow
@pytest.mark.parametrize(
    "algorithm",
    [
        {"name": "nsga2"},
        {"name": "nsga3"},
        {"name": "smsemoa"},
        {"name": "random"},
        {"name": "surrogate", "pool": 5, "n_initial": 6},
        {"name": "moead", "ref_partitions": 3},
        {"name": "nsga2", "duplicates": "genome"},
        {"name": "nsga2", "duplicates": "none"},
    ],
)
def test_every_algorithm_runs(tmp_path, algorithm):
    if algorithm.get("duplicates") in ("genome", "none"):
        algorithm = {**algorithm, "reject_evaluated": False}
    r = run_search(toy_config(tmp_path, algorithm=algorithm, termination={"generations": 4}))
    assert r.status in ("completed", "exhausted") and r.unique_designs >= 2
    # the cache: one evaluator call per unique design, whatever pymoo counts
    assert r.evaluator_calls == r.unique_designs <= r.n_eval
    # the front: the valid designs no other stored design dominates, by brute force
    designs = read_table(r.run_dir, "designs")
    valid = designs[designs["valid"]]
    F = valid[["faces", "singular", "inv_length"]].to_numpy()
    assert r.front and sorted(r.front) == sorted(valid["design"].iloc[non_dominated(F)])


def test_random_search_proposes_only_unseen_designs(tmp_path):
    r = run_search(
        toy_config(tmp_path, algorithm={"name": "random"}, termination={"generations": 3})
    )
    reasons = read_table(r.run_dir, "genomes")["reason"].dropna().unique()
    # each offspring is a new design or the first genome of a new invalid reason
    assert r.n_eval == r.unique_designs + len(reasons)


@dataclass(frozen=True)
class Fragile:
    """Raises on three-face designs; otherwise the toy evaluator."""

    inner: object

    def evaluate(self, mesh):
        if mesh.n_faces == 3:
            raise ArithmeticError("three faces are too many")
        return self.inner.evaluate(mesh)


@pytest.mark.slow
def test_invalid_designs_never_end_a_run(tmp_path):
    toy = get_problem("toy", teeth=3, reject_faces=1)
    problem = DesignProblem("toy", toy.space, Fragile(toy.evaluator), toy.objectives)
    r = run_search(
        toy_config(
            tmp_path, params={"teeth": 3, "reject_faces": 1}, termination={"generations": 99}
        ),
        problem=problem,
    )
    assert r.status == "exhausted" and r.unique_designs == 10
    designs = read_table(r.run_dir, "designs")
    invalid = designs[~designs["valid"]]
    reasons = set(invalid["reason"])
    assert "rejected: 1 faces" in reasons
    assert any(x.startswith("evaluator raised ArithmeticError: three faces") for x in reasons)
    assert invalid[list(toy.objectives)].isna().all().all()
    assert not set(invalid["design"]) & set(r.front)
    assert r.valid_designs == len(designs) - len(invalid)
    # invalid genomes are counted by reason in the run row
    counts = read_table(r.run_dir, "run").iloc[0]["invalid"]
    assert counts["rejected: 1 faces"] >= 1 and sum(counts.values()) >= len(invalid)


@pytest.mark.slow
def test_same_seed_same_store_and_processes_match_serial(tmp_path):
    config = toy_config(tmp_path, name="a", seed=4)
    a = run_search(config)
    with ProcessExecutor(2) as ex:
        b = run_search(replace(config, output=tmp_path / "b"), executor=ex)
    c = run_search(toy_config(tmp_path, name="c", seed=5))
    assert store_contents(a.run_dir) == store_contents(b.run_dir)
    assert store_contents(a.run_dir)["generations"] != store_contents(c.run_dir)["generations"]


@pytest.mark.slow
def test_an_existing_run_is_not_overwritten(tmp_path):
    config = toy_config(tmp_path)
    run_search(config)
    with pytest.raises(ConfigError, match="--resume"):
        run_search(config)


class LostScheduler(SerialExecutor):
    """Serial, until its fifth task: then the connection to the cluster is lost."""

    def __init__(self):
        super().__init__()
        self.done = 0

    def _do(self, fn, items):
        for i, item in enumerate(items):
            self.done += 1
            if self.done == 5:
                raise ConnectionError("scheduler tcp://10.0.0.1:8786 is gone")
            yield i, fn(item)


@pytest.mark.slow
def test_a_run_ended_by_an_error_is_recorded_as_failed(tmp_path):
    config = toy_config(tmp_path, termination={"generations": 5})
    with pytest.raises(ConnectionError, match="is gone"):
        run_search(config, executor=LostScheduler())
    run = read_table(config.output, "run").iloc[0]
    assert run["status"] == "failed"
    assert run["stop_reason"] == "ConnectionError: scheduler tcp://10.0.0.1:8786 is gone"
    assert run["unique_designs"] == len(read_table(config.output, "designs")) == 4
    # a failed run resumes like a killed one, to the uninterrupted result
    r = run_search(config, resume=True)
    assert r.status == "completed" and r.reused == 4
    assert store_contents(config.output) == store_contents(
        run_search(replace(config, output=tmp_path / "straight")).run_dir
    )
