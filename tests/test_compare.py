"""The comparison over seeds: a toy enumeration, nsga2 and random search on 3 seeds, and the
report (every table parsed back, every figure embedded), checked against the stores."""

import base64
import math

import numpy as np
import pandas as pd
import pytest

from analysis.compare import (
    DEFAULT_SEEDS,
    comparison_budget,
    comparison_seeds,
    design_roles,
    run_comparison,
)
from analysis.run_report import as_enumerated, largest_deviation
from grammar_evo.config import parse_config
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import as_genome, decode, parse_genome
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.results import load_run
from grammar_evo.search.store import read_table
from problems.catalog import saved_mesh
from tests.test_report import Page

SEEDS = (1, 2, 3)
LIMIT = 6
PROBLEM = {"name": "toy", "params": {"teeth": 3, "reject_faces": 3}}
OBJECTIVES = ["faces", "singular", "inv_length"]


def toy_config(output, **top):
    return parse_config(
        {
            "name": "cmp",
            "output": str(output),
            "problem": PROBLEM,
            "algorithm": {"name": "nsga2", "pop_size": 4},
            "termination": {"generations": 3, "unique_evaluations": LIMIT},
            "executor": {"kind": "serial"},
            **top,
        }
    )


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    return run_comparison(toy_config(tmp_path_factory.mktemp("cmp")), SEEDS)


def exact_keys(table):
    """The valid designs that no valid design dominates, by brute force."""
    valid = table[table["valid"]]
    F = valid[OBJECTIVES].to_numpy()
    return {
        k
        for k, f in zip(valid["key"], F, strict=True)
        if not any(np.all(g <= f) and np.any(g < f) for g in F)
    }


def test_seeds_and_budget_rules(tmp_path):
    assert comparison_seeds(toy_config(tmp_path)) == DEFAULT_SEEDS == tuple(range(1, 11))
    assert comparison_seeds(toy_config(tmp_path, seeds=[4, 7])) == (4, 7)
    assert comparison_seeds(toy_config(tmp_path), [3]) == (3,)
    for bad in ([], [1, 1]):
        with pytest.raises(ConfigError, match="distinct seeds"):
            comparison_seeds(toy_config(tmp_path), bad)
    assert comparison_budget([8, 4, 9]) == 8 and comparison_budget([8, 4, 9], 6) == 6
    assert comparison_budget([3, 4]) == 4  # the median 3.5, rounded up
    with pytest.raises(ValueError, match="no runs"):
        comparison_budget([])


ENUMERATED = pd.DataFrame(
    {"key": [b"a", b"b", b"c"], "valid": [True, True, False], "f": [1.0, 0.0, np.nan]}
)


def test_runs_are_measured_on_the_enumeration_values():
    run = pd.DataFrame(
        {
            "key": [b"b", b"a", b"c"],
            "valid": [True, True, True],
            "f": [0.5, 1.01, 7.0],
            "eval_order": [1, 2, 3],
        }
    )
    same = as_enumerated(run, ENUMERATED, ["f"])
    assert same["f"].tolist()[:2] == [0.0, 1.0] and np.isnan(same["f"].iloc[2])
    assert same["valid"].tolist() == [True, True, False]
    assert same["eval_order"].tolist() == [1, 2, 3]
    # relative to the enumeration's value, absolute where it is 0; c is invalid there
    assert largest_deviation([run], ENUMERATED, ["f"]) == pytest.approx(0.5)
    assert largest_deviation([run.iloc[1:2]], ENUMERATED, ["f"]) == pytest.approx(0.01)
    with pytest.raises(ValueError, match="does not"):
        as_enumerated(pd.DataFrame({"key": [b"z"], "valid": [True], "f": [1.0]}), ENUMERATED, ["f"])


@pytest.mark.slow
def test_runs_share_the_budget(comparison):
    runs = {key: read_table(r.run_dir, "designs") for key, r in comparison.runs.items()}
    assert sorted(runs) == [(m, s) for m in ("nsga2", "random") for s in SEEDS]
    used = [len(runs[("nsga2", s)]) for s in SEEDS]
    assert comparison.budget == min(math.ceil(np.median(used)), LIMIT)
    for seed in SEEDS:
        run = read_table(comparison.runs[("random", seed)].run_dir, "run").iloc[0]
        assert run["config"]["algorithm"]["name"] == "random"
        assert run["config"]["termination"]["unique_evaluations"] == comparison.budget
        # random search stops at the end of the generation reaching the budget
        assert len(runs[("random", seed)]) >= comparison.budget
        assert sorted(runs[("random", seed)]["eval_order"]) == list(
            range(1, len(runs[("random", seed)]) + 1)
        )


@pytest.mark.slow
def test_the_comparison_table(comparison):
    table = comparison.table.set_index("method")
    assert list(table.index) == ["nsga2", "random", "enumeration"]
    for stat in ("hv_ratio", "igd_plus", "epsilon", "recall", "evaluations"):
        for q in ("median", "q25", "q75"):
            assert f"{stat}_{q}" in table.columns
    enumeration = read_table(comparison.enumeration.run_dir, "designs")
    exact = exact_keys(enumeration)
    assert table.loc["enumeration", "evaluations_median"] == len(enumeration) == 10
    assert table.loc["enumeration", "recall_median"] == 1
    for method in ("nsga2", "random"):
        recalls = []
        for seed in SEEDS:
            run = read_table(comparison.runs[(method, seed)].run_dir, "designs")
            seen = run[run["valid"] & (run["eval_order"] <= comparison.budget)]
            recalls.append(len(exact & set(seen["key"])) / len(exact))
        row = table.loc[method]
        assert row["runs"] == len(SEEDS) and row["evaluations_median"] == comparison.budget
        assert row["recall_median"] == pytest.approx(np.median(recalls))
        assert row["recall_q25"] == pytest.approx(np.percentile(recalls, 25))
        assert row["recall_q75"] == pytest.approx(np.percentile(recalls, 75))
    # on the enumeration's values no found set can dominate more than the exact front
    finals = pd.read_csv(comparison.out_dir / "final_indicators_of_every_run.csv")
    assert np.all(finals["hv_ratio"] <= 1 + 1e-12)
    full = finals.loc[finals["recall"] == 1, "hv_ratio"].tolist()
    assert full == pytest.approx([1.0] * len(full))


@pytest.mark.slow
def test_the_report_is_self_contained_and_parses_back(comparison):
    files = comparison.report
    out = comparison.out_dir
    page = Page(files.html.read_text())
    pngs = sorted(out.glob("*.png"))
    assert {p.stem for p in pngs} == {
        "anytime",
        "fronts",
        "exact_pareto",
        "gallery",
        "similarity_map",
    }
    for png in pngs:
        assert png.stat().st_size > 0 and png.with_suffix(".svg").stat().st_size > 0
    # every image is embedded: one per figure and per pictured design, the PNG's own bytes
    pictures = sorted((out / "designs").glob("*.png"))
    exact = load_run(comparison.enumeration.run_dir).front["design"]
    assert {p.stem for p in pictures} == {f"design_{d}" for d in exact}
    assert len(page.images) == len(pngs) + len(pictures)
    embedded = {base64.b64decode(src.split(",", 1)[1]) for src in page.images}
    assert all(src.startswith("data:image/png;base64,") for src in page.images)
    assert embedded == {p.read_bytes() for p in pngs + pictures}
    # every table is in the page and in a CSV that parses back with the page's rows
    assert len(page.tables) == len(files.tables)
    for path, rows in zip(files.tables, page.tables, strict=True):
        df = pd.read_csv(path)
        assert len(df) == len(rows) - 1 and len(df.columns) == len(rows[0])
    shown = pd.read_csv(out / "comparison_over_seeds_median_q25_q75.csv")
    assert list(shown["method"]) == ["nsga2", "random", "enumeration"]
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 2 * len(SEEDS) and set(runs["status"]) <= {"completed", "exhausted"}
    md = files.markdown.read_text()
    for heading in (
        "Comparison over seeds",
        "Anytime indicators",
        "Design gallery",
        "Similarity map",
        "Runs",
    ):
        assert f"## {heading}" in md


@pytest.mark.slow
def test_the_similarity_map(comparison):
    out = comparison.out_dir
    labels = pd.read_csv(out / "similarity_map.csv", keep_default_na=False)
    D = pd.read_csv(out / "distances.csv", index_col="design")
    enumeration = read_table(comparison.enumeration.run_dir, "designs")
    assert list(labels["design"]) == list(D.index) == list(D.columns)
    assert list(labels["design"]) == list(enumeration["design"])
    M = D.to_numpy()
    assert np.array_equal(M, M.T) and np.all(np.diag(M) == 0)
    assert np.all(M[~np.eye(len(M), dtype=bool)] > 0)  # distinct designs are not isomorphic
    problem = get_problem(PROBLEM["name"], **PROBLEM["params"])
    strips = [decode(problem.space, parse_genome(g)).mesh.n_strips for g in enumeration["genome"]]
    for i in range(len(M)):
        for j in range(len(M)):
            # d = n1 + n2 - 2 n0 with a common submesh of n0 <= min(n1, n2) strips
            assert M[i, j] >= abs(strips[i] - strips[j])
            assert (M[i, j] - strips[i] - strips[j]) % 2 == 0
    supermesh = decode(problem.space, (True,) * problem.space.n_genes).key
    marked = labels[labels["role"] == "supermesh"]
    assert len(marked) == 1
    assert enumeration.set_index("design").loc[marked["design"].iloc[0], "key"] == supermesh
    assert list(labels["distance_to_supermesh"]) == list(M[marked.index[0]])
    invalid = set(enumeration.loc[~enumeration["valid"], "design"])
    assert set(labels.loc[labels["role"] == "evaluation-invalid", "design"]) == invalid
    pareto = {
        d
        for d, k in zip(enumeration["design"], enumeration["key"], strict=True)
        if k in exact_keys(enumeration)
    }
    assert set(labels.loc[labels["role"] == "pareto", "design"]) == pareto - set(marked["design"])


@pytest.mark.slow
def test_pillow_inputs_are_marked():
    problem = get_problem("pillow")
    genomes = decode_all(problem.space).genomes
    keys = sorted(genomes)
    table = pd.DataFrame({"key": keys, "valid": True, "pareto": False})
    roles = design_roles(problem, table)
    assert sorted(roles.values()) == ["input", "input", "submesh", "supermesh"]

    def marked(role):
        return [
            decode(problem.space, as_genome(genomes[keys[i]][0], problem.space.n_genes)).mesh
            for i, r in roles.items()
            if r == role
        ]

    # design a and the submesh are no designs as saved: decoding reduces their density
    assert canonical_key(saved_mesh("pillow_design_a")) not in genomes
    for name, role in (
        ("pillow_design_a", "input"),
        ("pillow_design_b", "input"),
        ("pillow_submesh", "submesh"),
    ):
        reduced = reduce_density(saved_mesh(name))
        assert sum(is_isomorphic(m, reduced) for m in marked(role)) == 1, name
    assert is_isomorphic(marked("supermesh")[0], reduce_density(problem.space.supermesh))


@pytest.mark.slow
def test_stored_runs_are_refused_without_resume(comparison):
    config = toy_config(comparison.out_dir.parent)
    with pytest.raises(ConfigError, match="--resume"):
        run_comparison(config, SEEDS)
