"""The SQLite results store: what is written is read back, one pandas call per table."""

import os
import re
import sqlite3
import subprocess
import sys
from contextlib import closing
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.config import load_config
from grammar_evo.errors import ConfigError, StoreError
from grammar_evo.search import run_search
from grammar_evo.search.records import Record
from grammar_evo.search.store import (
    STORE_NAME,
    Store,
    genome_string,
    parse_genome,
    read_table,
    store_contents,
)


def new_store(path, objectives=("a", "b")):
    return Store.create(
        path / STORE_NAME,
        kind="search",
        problem="toy",
        objectives=objectives,
        seed=7,
        config={"name": "x"},
        executor={"kind": "serial"},
    )


def record(key=b"k1", valid=True, a=1.5, b=-2.0):
    return Record(
        key,
        (True, False, True),
        valid,
        None if valid else "too big",
        {"a": a, "b": b, "extra": 3.0} if valid else {},
        {"coarse_faces": 4},
        0.25,
        {"total": 0.25},
    )


def test_run_row(tmp_path):
    with new_store(tmp_path) as store:
        info = store.run_info()
    assert info["kind"] == "search" and info["seed"] == 7 and info["status"] == "running"
    assert info["objectives"] == ["a", "b"] and info["config"] == {"name": "x"}
    assert info["sessions"] == 1 and info["started"] and info["ended"] is None
    assert {"python", "pymoo", "numpy", "grammar_evo"} <= set(info["versions"])


def test_designs_round_trip(tmp_path):
    with new_store(tmp_path) as store:
        store.add_record(record(b"k1"), 2)
        store.add_record(record(b"k2", valid=False), 3)
        store.add_record(record(b"k1", a=99.0), 5)  # a stored design is kept as it was
        back = store.records()
    assert back == {b"k1": record(b"k1"), b"k2": record(b"k2", valid=False)}
    df = read_table(tmp_path, "designs")
    assert list(df["key"]) == [b"k1", b"k2"] and list(df["generation"]) == [2, 3]
    assert df["valid"].tolist() == [True, False]
    assert df.loc[0, "a"] == 1.5 and df.loc[0, "b"] == -2.0 and df.loc[0, "genome"] == "101"
    assert df.loc[0, "metrics"] == {"a": 1.5, "b": -2.0, "extra": 3.0}
    assert df.loc[0, "geometry"] == {"coarse_faces": 4}
    # an invalid design has its reason and no objective values
    assert df.loc[1, "reason"] == "too big" and df[["a", "b"]].iloc[1].isna().all()


def test_eval_order_is_the_order_of_storing(tmp_path):
    with new_store(tmp_path) as store:
        for key, generation in ((b"c", 5), (b"a", 1), (b"b", 3)):
            store.add_record(record(key), generation)
        store.add_record(record(b"a"), 7)  # stored already: keeps its place
    df = read_table(tmp_path, "designs")
    assert dict(zip(df["key"], df["eval_order"], strict=True)) == {b"c": 1, b"a": 2, b"b": 3}


def test_a_schema_1_store_gets_its_eval_order(tmp_path):
    with new_store(tmp_path) as store:
        for key in (b"z", b"x", b"y"):
            store.add_record(record(key), 1)
    # a store as schema 1 wrote it: no eval_order column
    with closing(sqlite3.connect(tmp_path / STORE_NAME)) as con:
        con.execute("ALTER TABLE designs DROP COLUMN eval_order")
        con.execute("UPDATE run SET schema = 1")
        con.commit()
    df = read_table(tmp_path, "designs")
    assert dict(zip(df["key"], df["eval_order"], strict=True)) == {b"z": 1, b"x": 2, b"y": 3}
    with Store.open(tmp_path) as store:  # opening (to resume) adds the column
        store.add_record(record(b"w"), 2)
    df = read_table(tmp_path, "designs")
    assert dict(zip(df["key"], df["eval_order"], strict=True)) == {
        b"z": 1,
        b"x": 2,
        b"y": 3,
        b"w": 4,
    }
    assert read_table(tmp_path, "run").loc[0, "schema"] == 2


def test_each_record_is_committed_at_once(tmp_path):
    store = new_store(tmp_path)
    store.add_record(record(), 1)
    # another connection (another process) sees it before the store is closed
    with sqlite3.connect(tmp_path / STORE_NAME) as con:
        assert con.execute("SELECT COUNT(*) FROM designs").fetchone()[0] == 1
    store.close()


def test_genomes_and_generations(tmp_path):
    row = {
        "generation": 1,
        "offspring": 4,
        "n_eval": 4,
        "unique_designs": 2,
        "valid_designs": 1,
        "front_size": 1,
        "population": ["d1", None],
        "population_genomes": ["10", "01"],
        "front": ["d1"],
        "ideal": [1.0, 2.0],
        "nadir": [1.0, 2.0],
    }
    with new_store(tmp_path) as store:
        store.add_genomes([("10", "d1", b"k", None, 1), ("01", None, None, "empty", 1)])
        store.add_genomes([("10", "d9", b"z", None, 4)])  # the first sighting stays
        store.add_generation(row)
        assert store.generation(1) == row and store.generation(2) is None
        store.finish(
            "completed", "done", generations=1, n_eval=4, unique_designs=2, invalid={"empty": 1}
        )
    genomes = read_table(tmp_path, "genomes")
    assert genomes["genome"].tolist() == ["01", "10"]
    assert genomes.set_index("genome").loc["10", "design"] == "d1"
    gens = read_table(tmp_path, "generations")
    assert gens.loc[0, "population"] == ["d1", None] and gens.loc[0, "front"] == ["d1"]
    run = read_table(tmp_path, "run").iloc[0]
    assert run["status"] == "completed" and run["invalid"] == {"empty": 1} and run["ended"]


def test_resume_session(tmp_path):
    new_store(tmp_path).close()
    with Store.open(tmp_path) as store:
        store.begin_session({"name": "y"}, {"kind": "process"})
        info = store.run_info()
    assert info["sessions"] == 2 and info["config"] == {"name": "y"}
    assert info["executor"] == {"kind": "process"}


def test_contents_ignore_timings(tmp_path):
    for name, seconds in (("one", 0.1), ("two", 9.0)):
        (tmp_path / name).mkdir()
        with new_store(tmp_path / name) as store:
            store.add_record(
                Record(
                    b"k", (True,), True, None, {"a": 1.0, "b": 2.0}, {}, seconds, {"total": seconds}
                ),
                1,
            )
            # an invalid design's metrics are NaN: equal contents all the same
            store.add_record(
                Record(b"n", (False,), False, "bad", {"a": float("nan")}, {}, seconds), 1
            )
    assert store_contents(tmp_path / "one") == store_contents(tmp_path / "two")
    with Store.open(tmp_path / "two") as store:
        store.add_record(record(b"other"), 1)
    assert store_contents(tmp_path / "one") != store_contents(tmp_path / "two")


def test_errors(tmp_path):
    new_store(tmp_path).close()
    with pytest.raises(ConfigError, match="--resume"):
        new_store(tmp_path)
    with pytest.raises(ConfigError, match="no results store"):
        Store.open(tmp_path / "nowhere")
    with pytest.raises(ConfigError, match="table must be one of"):
        read_table(tmp_path, "people")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / STORE_NAME).write_text("not a database")
    with pytest.raises(StoreError, match="junk/results.sqlite is not a grammar_evo results"):
        Store.open(tmp_path / "junk")
    for bad in (("valid",), ("a b",), ("1x",), ("eval_order",)):
        with pytest.raises(ConfigError, match="cannot be a store column"):
            new_store(tmp_path / f"o{len(bad[0])}{bad[0][0]}", objectives=bad)


def cli(*args):
    quiet = ["--quiet"] if args[0] == "run" else []
    return subprocess.run(
        [sys.executable, "-m", "grammar_evo.cli", *map(str, args), *quiet],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


@settings(max_examples=50, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=30))
def test_genome_strings(bits):
    genome = tuple(bits)
    text = genome_string(genome)
    assert len(text) == len(genome) and set(text) <= {"0", "1"}
    assert text[0] == ("1" if genome[0] else "0")
    assert parse_genome(text) == genome


# --- damaged, truncated, garbage and read-only stores: one clear error naming the file

ROOT = Path(__file__).resolve().parents[1]
CONFIG = """name = "t"
seed = 1
output = "run"
[problem]
name = "toy"
[algorithm]
pop_size = 6
[termination]
generations = 2
[executor]
kind = "serial"
"""


def stored_run(tmp_path):
    """A real run's directory and its config file."""
    config = tmp_path / "c.toml"
    config.write_text(CONFIG)
    run_search(load_config(config))
    return tmp_path / "run", config


def truncate(db):
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 2])


def garbage(db):
    db.write_bytes(bytes(range(256)) * 40)


def empty(db):
    db.write_bytes(b"")


def corrupt_index(db):
    """Damage the designs' key index only: reading the table still works, SQLite's integrity
    check does not pass."""
    with closing(sqlite3.connect(db)) as con:
        root = con.execute(
            "SELECT rootpage FROM sqlite_master WHERE name = 'sqlite_autoindex_designs_1'"
        ).fetchone()[0]
        page = con.execute("PRAGMA page_size").fetchone()[0]
        assert len(con.execute("SELECT * FROM designs").fetchall()) > 0
    with db.open("r+b") as f:
        f.seek(root * page - 100)  # the cells, at the end of the index's page
        f.write(bytes(range(100)))
    with closing(sqlite3.connect(db)) as con:  # the table itself still reads
        assert len(con.execute("SELECT * FROM designs").fetchall()) > 0


def sql(*statements):
    def damage(db):
        with closing(sqlite3.connect(db)) as con:
            for statement in statements:
                con.execute(statement)
            con.commit()

    return damage


DAMAGES = {
    "truncated": (truncate, "is not a grammar_evo results store, or is damaged"),
    "garbage": (garbage, "is not a grammar_evo results store, or is damaged"),
    "empty file": (empty, "is not a grammar_evo results store: it has no table 'run'"),
    "corrupt index": (corrupt_index, "damaged"),
    "no generations table": (sql("DROP TABLE generations"), "it has no table 'generations'"),
    "no run row": (sql("DELETE FROM run"), "its run table has 0 rows, not 1"),
    "run JSON": (sql("UPDATE run SET config = '{broken'"), "run.config holds '{broken'"),
    "designs JSON": (sql("UPDATE designs SET metrics = 'nan]'"), "designs.metrics"),
    "objective column": (
        sql("ALTER TABLE designs DROP COLUMN faces"),
        "table 'designs' lacks the columns faces",
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_store_gives_one_clear_error(tmp_path, damage):
    run_dir, config = stored_run(tmp_path)
    db = run_dir / STORE_NAME
    spoil, message = DAMAGES[damage]
    spoil(db)
    with pytest.raises(StoreError, match=re.escape(str(db))) as err:
        read_table(run_dir, "designs")
    assert message in str(err.value)
    for command in (("report", run_dir), ("run", config, "--resume")):
        out = cli(*command)
        assert out.returncode == 2, out.stderr
        assert out.stderr.startswith(f"grammar-evo: error: {db}") and message in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1  # one line, no traceback


def test_a_damaged_store_is_not_resumed(tmp_path):
    run_dir, config = stored_run(tmp_path)
    db = run_dir / STORE_NAME
    corrupt_index(db)
    spoilt = db.read_bytes()
    with pytest.raises(StoreError, match="damaged"):
        Store.open(run_dir)
    with pytest.raises(StoreError, match="damaged"):
        run_search(load_config(config), resume=True)
    assert db.read_bytes() == spoilt  # nothing written into it


@pytest.fixture
def read_only():
    """Make a file read-only for this process: chattr +i as root (whom mode bits do not
    bind), chmod otherwise; undone at the end."""
    done = []

    def make(path):
        if os.geteuid() == 0:
            if subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode:
                pytest.skip("cannot make a file read-only for root here (no chattr +i)")
            done.append(lambda: subprocess.run(["chattr", "-i", str(path)], check=True))
        else:
            path.chmod(0o444)
            done.append(lambda: path.chmod(0o644))

    yield make
    for undo in done:
        undo()


@pytest.mark.slow
def test_a_read_only_store_is_read_but_not_resumed(tmp_path, read_only):
    run_dir, config = stored_run(tmp_path)
    db = run_dir / STORE_NAME
    before = db.read_bytes()
    read_only(db)
    with pytest.raises(OSError):
        db.open("r+b")
    designs = read_table(run_dir, "designs")  # reading needs no write
    assert len(designs) == read_table(run_dir, "run").iloc[0]["unique_designs"] > 0
    out = cli("report", run_dir)
    assert out.returncode == 0, out.stderr
    assert (run_dir / "report.md").is_file()
    with pytest.raises(StoreError, match=f"{re.escape(str(db))} is read-only"):
        Store.open(run_dir)
    out = cli("run", config, "--resume")
    assert out.returncode == 2
    assert out.stderr.strip() == (
        f"grammar-evo: error: {db} is read-only: resuming writes to "
        "the store; make it writable, or copy the run directory and "
        "resume the copy"
    )
    assert db.read_bytes() == before


def test_reading_never_writes_the_store(tmp_path):
    run_dir, _ = stored_run(tmp_path)
    db = run_dir / STORE_NAME
    before = db.read_bytes()
    # a schema-1 store: reading gives eval_order without adding the column
    with closing(sqlite3.connect(db)) as con:
        con.execute("ALTER TABLE designs DROP COLUMN eval_order")
        con.commit()
    before = db.read_bytes()
    for table in ("run", "designs", "genomes", "generations"):
        read_table(run_dir, table)
    with Store.open(run_dir, readonly=True) as store:
        assert store.records() and store.run_info()["kind"] == "search"
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            store.add_genomes([("1", None, None, "empty", 1)])
    assert db.read_bytes() == before
