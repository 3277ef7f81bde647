"""The SQLite file under a results store: connections (read-only, or writing in WAL mode),
creation in one step, and the checks that tell a damaged file from a store.

Every failure names the file and is a :class:`~grammar_evo.errors.StoreError`, so that the
command line prints one line instead of SQLite's, pandas' or json's exception.
"""

from __future__ import annotations

import json
import os
import sqlite3
import tempfile
from collections.abc import Callable, Iterable, Mapping
from contextlib import closing
from pathlib import Path
from typing import Any

from grammar_evo.errors import StoreError

# a store being created is built under this suffix and renamed when complete
PARTIAL_SUFFIX = ".partial"


def connect_write(path: Path) -> sqlite3.Connection:
    """A connection that writes ``path`` in WAL mode."""
    con = sqlite3.connect(path)
    # WAL keeps committed transactions across a kill -9; NORMAL skips the fsync per commit
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("PRAGMA synchronous=NORMAL")
    return con


def connect_read(path: Path) -> sqlite3.Connection:
    """A read-only connection to ``path``: nothing done through it can change the file.

    Raises
    ------
    StoreError
        If the file cannot be opened.
    """
    uri = Path(path).resolve().as_uri()
    try:
        con = sqlite3.connect(f"{uri}?mode=ro", uri=True)
        try:
            con.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            return con
        except sqlite3.OperationalError as err:
            con.close()
            if "unable to open" not in str(err):
                raise
        # a WAL store in a folder where SQLite cannot create its shared-memory file: nobody
        # can write the store there either, so it is read as an immutable file
        return sqlite3.connect(f"{uri}?mode=ro&immutable=1", uri=True)
    except sqlite3.DatabaseError as err:
        raise StoreError(
            f"{path} is not a grammar_evo results store, or is damaged: {err}"
        ) from err


def writable(path: Path) -> bool:
    """Whether this process can write ``path`` (tried, not guessed from the mode bits, which
    do not bind root nor reflect immutable files)."""
    try:
        os.close(os.open(path, os.O_RDWR))
    except OSError:
        return False
    return True


def check_integrity(con: sqlite3.Connection, path: Path) -> None:
    """Run SQLite's integrity check on ``con``.

    Raises
    ------
    StoreError
        If the file is not a database or the check finds damage.
    """
    try:
        rows = [r[0] for r in con.execute("PRAGMA integrity_check")]
    except sqlite3.DatabaseError as err:
        raise StoreError(
            f"{path} is not a grammar_evo results store, or is damaged: {err}"
        ) from err
    if rows != ["ok"]:
        raise StoreError(
            f"{path} is damaged (SQLite integrity check: {rows[0]}"
            f"{f'; {len(rows) - 1} more problems' if len(rows) > 1 else ''}): "
            "restore it from a copy, or start a new run directory"
        )


def check_tables(con: sqlite3.Connection, path: Path, columns: Mapping[str, Iterable[str]]) -> None:
    """Check that ``con`` has each table of ``columns`` with at least those columns.

    Raises
    ------
    StoreError
        Naming the missing table or columns.
    """
    for table, needed in columns.items():
        have = {row[1] for row in con.execute(f"PRAGMA table_info({table})")}
        if not have:
            raise StoreError(
                f"{path} is not a grammar_evo results store: it has no table {table!r}"
            )
        missing = [c for c in needed if c not in have]
        if missing:
            raise StoreError(
                f"{path} is damaged: table {table!r} lacks the columns {', '.join(missing)}"
            )


def loads(text: str | None, path: Path, where: str) -> Any:
    """``text`` decoded from JSON (None stays None).

    Raises
    ------
    StoreError
        If ``text`` is not JSON; ``where`` says which table and column held it.
    """
    if text is None:
        return None
    try:
        return json.loads(text)
    except (TypeError, ValueError) as err:
        raise StoreError(
            f"{path} is damaged: {where} holds {str(text)[:40]!r}, which is not JSON ({err})"
        ) from err


def create_atomically(path: Path, build: Callable[[sqlite3.Connection], None]) -> None:
    """Create the database ``path`` whole or not at all: ``build`` fills a temporary file
    beside it, which then replaces ``path`` in one rename. A process killed before the rename
    leaves only the temporary file (see :func:`discard_partial`), never a half-made store.

    The caller must ensure that nobody else creates ``path`` meanwhile (the run's lock).
    """
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=PARTIAL_SUFFIX, dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        with closing(sqlite3.connect(tmp)) as con:
            build(con)
            con.commit()
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def discard_partial(path: Path) -> list[Path]:
    """Remove what a killed :func:`create_atomically` of ``path`` left behind; return it.

    Only for a caller that holds the run's lock: otherwise the files may be another
    process's store in the making.
    """
    left = sorted(path.parent.glob(f".{path.name}.*{PARTIAL_SUFFIX}*"))
    for p in left:
        p.unlink(missing_ok=True)
    return left
