"""The results store: one SQLite database (``results.sqlite``) per run directory.

Tables (read each back with :func:`read_table`, one call per table):

``run``
    One row: kind (``search`` or ``enumeration``), problem, objectives, seed, config, executor,
    package versions, started / ended (UTC), sessions (1 + resumes), status (``running``,
    ``completed``, ``exhausted``, ``interrupted``, ``failed``), stop reason (for a failed
    run, the error), generations, pymoo ``n_eval``,
    unique designs, invalid genomes by reason.
``designs``
    Every evaluated design: key (primary key), short ``design`` id, the genome evaluated,
    validity and reason, one column per objective, all metrics, a geometry summary, the
    generation it was first seen in, evaluation seconds, stage timings and ``eval_order``:
    1 for the first design stored, 2 for the next... (the order evaluations completed in, so
    within one generation it depends on the executor).
``genomes``
    Every genome seen: its design (or none, with the decoding's reason) and generation.
``generations``
    Every completed generation: offspring count, pymoo ``n_eval``, unique and valid designs so
    far, the population (design ids, None for invalid genomes, and the genomes), the front of
    all valid designs so far (ids, ties kept) with its ideal and nadir points.

Each evaluation is committed as it arrives; the database runs in WAL mode, so a killed process
loses nothing that was committed. A store is created whole or not at all (built in a temporary
file beside it, then renamed), so a run killed while creating it leaves no store behind. Readers
(:func:`read_table`, ``Store.open(..., readonly=True)``) open it read-only and check its
integrity and schema first: a damaged file gives a :class:`~grammar_evo.errors.StoreError`
naming it, never a half-read table.
"""

from __future__ import annotations

import json
import platform
import re
import sqlite3
from collections.abc import Iterable, Sequence
from contextlib import closing
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from grammar_evo.design.space import genome_string, parse_genome
from grammar_evo.errors import ConfigError, StoreError
from grammar_evo.search.store_files import (
    check_integrity,
    check_tables,
    connect_read,
    connect_write,
    create_atomically,
    loads,
    writable,
)

if TYPE_CHECKING:
    from grammar_evo.search.records import Record

STORE_NAME = "results.sqlite"
# 2: designs.eval_order (stores of schema 1 get it on open, from insertion order)
SCHEMA_VERSION = 2
TABLES = ("run", "designs", "genomes", "generations")
_DESIGN_COLUMNS = (
    "key",
    "design",
    "genome",
    "valid",
    "reason",
    "metrics",
    "geometry",
    "generation",
    "seconds",
    "timings",
)
_JSON = {
    "run": ("objectives", "config", "executor", "versions", "invalid"),
    "designs": ("metrics", "geometry", "timings"),
    "genomes": (),
    "generations": ("population", "population_genomes", "front", "ideal", "nadir"),
}
_ORDER = {
    "run": "id",
    "designs": "generation, design",
    "genomes": "generation, genome",
    "generations": "generation",
}
_GENERATION_COLUMNS = (
    "generation",
    "offspring",
    "n_eval",
    "unique_designs",
    "valid_designs",
    "front_size",
    "population",
    "population_genomes",
    "front",
    "ideal",
    "nadir",
)
_PACKAGES = ("grammar_evo", "pymoo", "numpy", "scipy", "networkx", "igraph", "pandas")


def package_versions() -> dict[str, str]:
    """Versions of Python and of the packages that decide a run's results."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def store_path(run_dir: str | Path) -> Path:
    """The store of a run directory (or ``run_dir`` itself if it is a database file)."""
    run_dir = Path(run_dir)
    return run_dir if run_dir.suffix == ".sqlite" else run_dir / STORE_NAME


def _objective_columns(objectives: Sequence[str]) -> list[str]:
    taken = (*_DESIGN_COLUMNS, "eval_order")
    for name in objectives:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) or name in taken:
            raise ConfigError(
                f"objective name {name!r} cannot be a store column: it must be "
                f"an identifier other than {', '.join(taken)}"
            )
    return list(objectives)


def _build(con: sqlite3.Connection, columns: list[str], row: tuple) -> None:
    """Create a store's tables in ``con`` and its run row (``row``: kind, problem, objectives,
    seed, config, executor, versions, started, schema)."""
    objective_sql = "".join(f", {c} REAL" for c in columns)
    con.executescript(f"""
        CREATE TABLE run (id INTEGER PRIMARY KEY CHECK (id = 1), kind TEXT, problem TEXT,
            objectives TEXT, seed INTEGER, config TEXT, executor TEXT, versions TEXT,
            started TEXT, ended TEXT, sessions INTEGER, status TEXT, stop_reason TEXT,
            generations INTEGER, n_eval INTEGER, unique_designs INTEGER, invalid TEXT,
            schema INTEGER);
        CREATE TABLE designs (key BLOB PRIMARY KEY, design TEXT NOT NULL, genome TEXT,
            valid INTEGER NOT NULL, reason TEXT{objective_sql}, metrics TEXT,
            geometry TEXT, generation INTEGER, seconds REAL, timings TEXT,
            eval_order INTEGER);
        CREATE TABLE genomes (genome TEXT PRIMARY KEY, design TEXT, key BLOB, reason TEXT,
            generation INTEGER);
        CREATE TABLE generations (generation INTEGER PRIMARY KEY, offspring INTEGER,
            n_eval INTEGER, unique_designs INTEGER, valid_designs INTEGER,
            front_size INTEGER, population TEXT, population_genomes TEXT, front TEXT,
            ideal TEXT, nadir TEXT);
    """)
    con.execute(
        "INSERT INTO run (id, kind, problem, objectives, seed, config, executor, versions, "
        "started, sessions, status, invalid, schema) VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?, 1, "
        "'running', '{}', ?)",
        row,
    )


_REQUIRED = {
    "run": ("id", "kind", *_JSON["run"], "status", "sessions"),
    "designs": _DESIGN_COLUMNS,
    "genomes": ("genome", "design", "key", "reason", "generation"),
    "generations": _GENERATION_COLUMNS,
}


def _checked(con: sqlite3.Connection, path: Path) -> sqlite3.Connection:
    """``con``, once its file has passed SQLite's integrity check and has a store's tables,
    one run row with readable JSON, and a designs column per objective; closed otherwise.

    Raises
    ------
    StoreError
        Naming the file and what is wrong with it.
    """
    try:
        check_integrity(con, path)
        check_tables(con, path, _REQUIRED)
        rows = con.execute(f"SELECT {', '.join(_JSON['run'])} FROM run").fetchall()
        if len(rows) != 1:
            raise StoreError(f"{path} is damaged: its run table has {len(rows)} rows, not 1")
        values = {n: loads(t, path, f"run.{n}") for n, t in zip(_JSON["run"], rows[0], strict=True)}
        if not isinstance(values["objectives"], list):
            raise StoreError(f"{path} is damaged: run.objectives is not a list of names")
        check_tables(con, path, {"designs": [str(o) for o in values["objectives"]]})
        return con
    except sqlite3.DatabaseError as err:
        con.close()
        raise StoreError(
            f"{path} is not a grammar_evo results store, or is damaged: {err}"
        ) from err
    except BaseException:
        con.close()
        raise


class Store:
    """An open results store; create one with :meth:`create` or open one with :meth:`open`."""

    def __init__(self, path: Path, con: sqlite3.Connection):
        self.path = path
        self._con = con
        self.objectives = tuple(json.loads(self._one("SELECT objectives FROM run")))

    @classmethod
    def create(
        cls,
        path: str | Path,
        *,
        kind: str,
        problem: str,
        objectives: Sequence[str],
        seed: int | None,
        config: dict,
        executor: dict,
    ) -> Store:
        """Create a store for a new run.

        The store is built in a temporary file and renamed into place complete (see
        :func:`~grammar_evo.search.store_files.create_atomically`): a process killed meanwhile
        leaves no store, so the run can simply be started again.

        Raises
        ------
        ConfigError
            If ``path`` exists, or an objective name cannot be a column.
        """
        path = Path(path)
        if path.exists():
            raise ConfigError(
                f"{path} already exists: pass --resume to continue that run, "
                "or choose another output directory"
            )
        columns = _objective_columns(objectives)
        path.parent.mkdir(parents=True, exist_ok=True)
        row = (
            kind,
            problem,
            json.dumps(list(objectives)),
            seed,
            json.dumps(config),
            json.dumps(executor),
            json.dumps(package_versions()),
            now(),
            SCHEMA_VERSION,
        )
        create_atomically(path, lambda con: _build(con, columns, row))
        return cls(path, connect_write(path))

    @classmethod
    def open(cls, path: str | Path, *, readonly: bool = False) -> Store:
        """Open an existing store to resume its run (or, ``readonly``, only to read it), once
        it has passed SQLite's integrity check and has a store's schema.

        Raises
        ------
        ConfigError
            If there is no store at ``path``.
        StoreError
            If the file is not a store or is damaged, or is read-only and ``readonly`` is
            false.
        """
        path = store_path(path)
        if not path.is_file():
            raise ConfigError(f"no results store at {path}")
        if readonly:
            return cls(path, _checked(connect_read(path), path))
        if not writable(path):
            raise StoreError(
                f"{path} is read-only: resuming writes to the store; make it "
                "writable, or copy the run directory and resume the copy"
            )
        _checked(connect_read(path), path).close()
        try:
            con = connect_write(path)
            _add_eval_order(con)
        except sqlite3.DatabaseError as err:
            raise StoreError(f"cannot write {path}: {err}") from err
        return cls(path, con)

    def _one(self, sql: str, params: tuple = ()) -> Any:
        row = self._con.execute(sql, params).fetchone()
        return None if row is None else row[0]

    def run_info(self) -> dict[str, Any]:
        """The run row, JSON fields decoded."""
        cur = self._con.execute("SELECT * FROM run")
        row = dict(zip([d[0] for d in cur.description], cur.fetchone(), strict=True))
        for name in _JSON["run"]:
            row[name] = loads(row[name], self.path, f"run.{name}")
        return row

    def begin_session(self, config: dict, executor: dict) -> None:
        """Mark the run as running again (a resume), with its possibly new termination and
        executor."""
        self._con.execute(
            "UPDATE run SET sessions = sessions + 1, status = 'running', ended = NULL, "
            "config = ?, executor = ?, versions = ?",
            (json.dumps(config), json.dumps(executor), json.dumps(package_versions())),
        )
        self._con.commit()

    def add_record(self, record: Record, generation: int | None) -> None:
        """Store an evaluated design (committed at once) as the next in evaluation order; a
        design already stored is kept."""
        objective_values = [
            record.metrics.get(n) if record.valid else None for n in self.objectives
        ]
        columns = ", ".join((*_DESIGN_COLUMNS, *self.objectives, "eval_order"))
        marks = ", ".join("?" * (len(_DESIGN_COLUMNS) + len(self.objectives)))
        self._con.execute(
            f"INSERT OR IGNORE INTO designs ({columns}) VALUES ({marks}, "
            "(SELECT COALESCE(MAX(eval_order), 0) + 1 FROM designs))",
            (
                record.key,
                record.design,
                genome_string(record.genome),
                int(record.valid),
                record.reason,
                json.dumps(record.metrics),
                json.dumps(record.geometry),
                generation,
                record.seconds,
                json.dumps(record.timings),
                *objective_values,
            ),
        )
        self._con.commit()

    def records(self) -> dict[bytes, Record]:
        """Every stored evaluation, by design key."""
        from grammar_evo.search.records import Record

        rows = self._con.execute(
            "SELECT key, genome, valid, reason, metrics, geometry, seconds, timings FROM designs"
        )
        out = {}
        for key, genome, valid, reason, metrics, geometry, seconds, timings in rows:
            try:
                bits = parse_genome(genome)
            except (TypeError, ValueError) as err:
                raise StoreError(
                    f"{self.path} is damaged: designs.genome {genome!r}: {err}"
                ) from err
            m, g, t = (
                loads(text, self.path, f"designs.{name} (genome {genome})")
                for name, text in (
                    ("metrics", metrics),
                    ("geometry", geometry),
                    ("timings", timings),
                )
            )
            out[key] = Record(key, bits, bool(valid), reason, m, g, seconds, t)
        return out

    def add_genomes(
        self, rows: Iterable[tuple[str, str | None, bytes | None, str | None, int | None]]
    ) -> None:
        """Store ``(genome, design id, key, reason, generation)`` rows; known genomes are kept."""
        self._con.executemany("INSERT OR IGNORE INTO genomes VALUES (?, ?, ?, ?, ?)", rows)
        self._con.commit()

    def generation(self, n: int) -> dict[str, Any] | None:
        """The stored row of generation ``n`` (JSON fields decoded), or None."""
        cur = self._con.execute("SELECT * FROM generations WHERE generation = ?", (n,))
        row = cur.fetchone()
        if row is None:
            return None
        out = dict(zip([d[0] for d in cur.description], row, strict=True))
        for name in _JSON["generations"]:
            out[name] = loads(out[name], self.path, f"generation {n}, {name}")
        return out

    def n_designs(self) -> int:
        """The number of stored designs."""
        return self._one("SELECT COUNT(*) FROM designs")

    def last_generation(self) -> int:
        """The number of the last stored generation (0 if none)."""
        return self._one("SELECT COALESCE(MAX(generation), 0) FROM generations")

    def add_generation(self, row: dict[str, Any]) -> None:
        """Store a completed generation (the keys of :data:`_GENERATION_COLUMNS`)."""
        values = [
            json.dumps(row[c]) if c in _JSON["generations"] else row[c] for c in _GENERATION_COLUMNS
        ]
        self._con.execute(
            f"INSERT INTO generations VALUES ({', '.join('?' * len(values))})", values
        )
        self._con.commit()

    def finish(
        self,
        status: str,
        stop_reason: str,
        *,
        generations: int,
        n_eval: int,
        unique_designs: int,
        invalid: dict[str, int],
    ) -> None:
        """Record the end of a session."""
        self._con.rollback()  # a statement an error interrupted, if the session ends by one
        self._con.execute(
            "UPDATE run SET ended = ?, status = ?, stop_reason = ?, generations = ?, "
            "n_eval = ?, unique_designs = ?, invalid = ?",
            (
                now(),
                status,
                stop_reason,
                generations,
                n_eval,
                unique_designs,
                json.dumps(dict(sorted(invalid.items()))),
            ),
        )
        self._con.commit()

    def end_session(self, status: str, reason: str) -> None:
        """Record that the session ended early: ``status`` (``failed`` after an error,
        ``interrupted``) and why. What was committed before stays."""
        self._con.rollback()  # a statement the error interrupted
        self._con.execute(
            "UPDATE run SET ended = ?, status = ?, stop_reason = ?", (now(), status, reason)
        )
        self._con.commit()

    def close(self) -> None:
        self._con.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _columns(con: sqlite3.Connection, table: str) -> list[str]:
    return [row[1] for row in con.execute(f"PRAGMA table_info({table})")]


def _add_eval_order(con: sqlite3.Connection) -> None:
    """Give a schema-1 store its ``eval_order`` column (see :data:`SCHEMA_VERSION`)."""
    if "eval_order" in _columns(con, "designs"):
        return
    # designs are only ever inserted, so their rowids run 1, 2, 3... in insertion order
    con.executescript(f"""
        ALTER TABLE designs ADD COLUMN eval_order INTEGER;
        UPDATE designs SET eval_order = rowid;
        UPDATE run SET schema = {SCHEMA_VERSION};
    """)


def read_table(run_dir: str | Path, table: str) -> pd.DataFrame:
    """Read one table of a store into a DataFrame, JSON columns decoded, rows in a stable
    order (designs and genomes by generation first seen, then id). A schema-1 store (opened
    read-only here) gets its designs' ``eval_order`` from insertion order.

    The store is opened read-only (reading never changes it, and a read-only store can be
    read) and checked first (see :meth:`Store.open`).

    Raises
    ------
    ConfigError
        If the table name is unknown or there is no store.
    StoreError
        If the file is not a store or is damaged.
    """
    if table not in TABLES:
        raise ConfigError(f"table must be one of {', '.join(TABLES)}, got {table!r}")
    path = store_path(run_dir)
    if not path.is_file():
        raise ConfigError(f"no results store at {path}")
    with closing(_checked(connect_read(path), path)) as con:
        extra = ""
        if table == "designs" and "eval_order" not in _columns(con, table):
            extra = ", rowid AS eval_order"  # as _add_eval_order
        try:
            df = pd.read_sql_query(f"SELECT *{extra} FROM {table} ORDER BY {_ORDER[table]}", con)
        except (sqlite3.DatabaseError, pd.errors.DatabaseError) as err:
            raise StoreError(f"{path} is damaged: reading table {table}: {err}") from err
    for name in _JSON[table]:
        df[name] = [loads(v, path, f"{table}.{name}") for v in df[name]]
    if "valid" in df:
        df["valid"] = df["valid"].astype(bool)
    return df


# what legitimately differs between two runs of one config and seed
VOLATILE = {
    "run": ("started", "ended", "versions", "sessions", "executor"),
    "designs": ("seconds", "timings", "eval_order"),
    "genomes": (),
    "generations": (),
}


def store_contents(run_dir: str | Path) -> dict[str, list[dict[str, Any]]]:
    """Every table of a store as rows, without what may differ between two runs of the same
    config and seed (timings, dates, versions, sessions, executor, the order evaluations
    completed in): equal contents mean equal results."""
    out = {}
    for table in TABLES:
        df = read_table(run_dir, table).drop(columns=list(VOLATILE[table]))
        out[table] = [_comparable(row) for row in df.to_dict("records")]
    return out


def _comparable(value: Any) -> Any:
    """``value`` with every missing number (NaN, None, pandas NA) as None, so that equal
    contents compare equal (NaN never equals itself)."""
    if isinstance(value, dict):
        return {k: _comparable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_comparable(v) for v in value]
    if isinstance(value, float) and value != value or value is None or value is pd.NA:
        return None
    return value
