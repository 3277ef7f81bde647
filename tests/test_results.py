"""A run in pandas (load_run): genomes come back as the strings SQLite holds, zeros kept; the
front is the brute-force non-dominated set; CSV genome cells read back as text; the report's
CSV files round-trip through plain pd.read_csv and keep their full names."""

import sqlite3

import numpy as np
import pandas as pd
import pytest

import grammar_evo as ge
from grammar_evo.search.records import Record
from grammar_evo.search.results import csv_table, genome_from_csv, genome_to_csv
from grammar_evo.search.store import STORE_NAME, Store


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    config = ge.parse_config(
        {
            "name": "pd",
            "seed": 3,
            "output": str(tmp_path_factory.mktemp("run")),
            "problem": {"name": "toy", "params": {"teeth": 3}},
            "executor": {"kind": "serial"},
            "algorithm": {"pop_size": 6},
            "termination": {"generations": 3},
        }
    )
    return ge.run_search(config).run_dir


def stored_genomes(run_dir):
    with sqlite3.connect(run_dir / STORE_NAME) as con:
        return dict(con.execute("SELECT design, genome FROM designs"))


@pytest.mark.slow
def test_load_run_gives_the_stored_genomes_as_strings(toy_run):
    run = ge.load_run(toy_run)
    stored = stored_genomes(toy_run)
    assert dict(zip(run.designs["design"], run.designs["genome"], strict=True)) == stored
    assert any(g.startswith("0") for g in stored.values())  # the case a number would lose
    assert all(isinstance(g, str) for g in run.genomes["genome"])
    assert run.objectives == ["faces", "singular", "inv_length"]
    assert list(run.generations["generation"]) == [1, 2, 3] and run.run["seed"] == 3
    with sqlite3.connect(toy_run / STORE_NAME) as con:
        keys = {d: k.hex() for d, k in con.execute("SELECT design, key FROM designs")}
    assert dict(zip(run.designs["design"], run.designs["key"], strict=True)) == keys


@pytest.mark.slow
def test_the_front_is_the_non_dominated_valid_designs(toy_run):
    run = ge.load_run(toy_run)
    valid = run.designs[run.designs["valid"]]
    F = valid[run.objectives].to_numpy()
    front = {
        d
        for d, f in zip(valid["design"], F, strict=True)
        if not any(np.all(g <= f) and np.any(g < f) for g in F)
    }
    assert set(run.front["design"]) == front and len(run.front) == len(front)


def test_other_metrics_get_columns_of_their_own(tmp_path):
    with Store.create(
        tmp_path / STORE_NAME,
        kind="search",
        problem="p",
        objectives=("a",),
        seed=1,
        config={},
        executor={},
    ) as store:
        store.add_record(
            Record(b"x", (False, True), True, None, {"a": 1.0, "mass": 2.5, "generation": 7.0}), 1
        )
        store.finish("completed", "done", generations=1, n_eval=1, unique_designs=1, invalid={})
    designs = ge.load_run(tmp_path).designs
    row = designs.iloc[0]
    assert (row["a"], row["mass"], row["metric_generation"], row["generation"]) == (
        1.0,
        2.5,
        7.0,
        1,
    )
    assert row["genome"] == "01" and row["key"] == b"x".hex()
    with pytest.raises(ge.ConfigError, match="no results store"):
        ge.load_run(tmp_path / "absent")


def test_csv_genome_cells_read_back_as_text(tmp_path):
    table = pd.DataFrame(
        {
            "genome": ["001011", "110000"],
            "population_genomes": [["0011", "0101"], None],
            "n": [1, 2],
        }
    )
    csv_table(table).to_csv(tmp_path / "t.csv", index=False)
    back = pd.read_csv(tmp_path / "t.csv")
    assert list(back["genome"]) == ["g001011", "g110000"]
    assert [genome_from_csv(c) for c in back["genome"]] == ["001011", "110000"]
    assert back["population_genomes"].iloc[0] == "['g0011', 'g0101']"
    assert list(table["genome"]) == ["001011", "110000"]  # the table itself is not changed
    assert genome_from_csv(genome_to_csv("0")) == "0"
    for bad in ("001011", "g", "g012"):
        with pytest.raises(ValueError, match="not a genome cell"):
            genome_from_csv(bad)
