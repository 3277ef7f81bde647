"""A search's report puts the run beside its space: the genomes, and with an enumeration beside
the run its designs and exact front, and how much of them the search evaluated and found."""

import numpy as np
import pandas as pd
import pytest

from analysis.indicators import key_strings
from analysis.run_report import write_run_report
from grammar_evo.config import parse_config
from grammar_evo.design.registry import get_problem
from grammar_evo.search import run_enumeration, run_search
from grammar_evo.search.store import read_table

PROBLEM = {"name": "toy", "params": {"teeth": 3, "reject_faces": 3}}
OBJECTIVES = ["faces", "singular", "inv_length"]


def config(out):
    return parse_config(
        {
            "name": "space",
            "seed": 1,
            "output": str(out),
            "problem": PROBLEM,
            "algorithm": {"pop_size": 4},
            "termination": {"generations": 2},
            "executor": {"kind": "serial"},
        }
    )


def summary(run_dir):
    write_run_report(run_dir)
    return pd.read_csv(run_dir / "run_summary.csv").set_index("item")["value"]


def non_dominated_keys(table):
    valid = table[table["valid"].astype(bool)]
    F = valid[OBJECTIVES].to_numpy(dtype=float)
    keys = key_strings(valid["key"])
    return {
        k
        for k, f in zip(keys, F, strict=True)
        if not any(np.all(g <= f) and np.any(g < f) for g in F)
    }


@pytest.mark.slow
def test_the_summary_gives_the_space_and_the_front_found(tmp_path):
    genomes = 2 ** get_problem(PROBLEM["name"], **PROBLEM["params"]).space.n_genes
    alone = run_search(config(tmp_path / "alone")).run_dir
    rows = summary(alone)
    assert rows["space"].startswith(f"{genomes} genomes; designs not enumerated")
    assert "exact front found" not in rows

    cfg = config(tmp_path / "beside")
    enumerated = read_table(run_enumeration(cfg).run_dir, "designs")
    run_dir = run_search(cfg).run_dir
    designs = read_table(run_dir, "designs")
    rows = summary(run_dir)
    assert rows["space"] == f"{genomes} genomes, {len(enumerated)} designs (enumerated)"
    assert rows["designs evaluated of the space"] == f"{len(designs)} of {len(enumerated)}"
    exact = non_dominated_keys(enumerated)
    found = exact & set(key_strings(designs["key"]))
    assert rows["exact front found"] == f"{len(found)} of {len(exact)} exact Pareto designs"
