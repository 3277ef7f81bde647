"""Run directories: a report never replaces a file it did not write, the output path is
checked, one process per run directory (the lock names its holder, a dead holder's lock is
taken over), a store killed while being created leaves nothing that blocks a new run, and a
session that ends by an error is recorded as failed."""

import hashlib
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from analysis.publish import MANIFEST
from analysis.run_report import write_run_report, write_tables
from grammar_evo.config import parse_config
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.errors import ConfigError
from grammar_evo.search import run_enumeration, run_search
from grammar_evo.search.rundir import LOCK_NAME, RunLock, lock_holder
from grammar_evo.search.store import STORE_NAME, read_table
from grammar_evo.search.store_files import PARTIAL_SUFFIX

ROOT = Path(__file__).resolve().parents[1]


def toy_config(output, generations=3, **extra):
    return parse_config(
        {
            "name": "t",
            "seed": 1,
            "output": str(output),
            "problem": {"name": "toy", "params": {"teeth": 4}},
            "algorithm": {"pop_size": 6},
            "termination": {"generations": generations},
            "executor": {"kind": "serial"},
            **extra,
        }
    )


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "grammar_evo.cli", *map(str, args), "--quiet"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


# --- a report never replaces a file it did not write


@pytest.mark.slow
@pytest.mark.parametrize("name", ["report.md", "designs.csv"])
def test_a_users_file_in_the_run_directory_survives(tmp_path, name):
    out = tmp_path / "run"
    out.mkdir()
    mine = out / name
    mine.write_bytes(b"my own notes\n\x00\xff")
    run_search(toy_config(out))
    with pytest.raises(ConfigError, match=f"{out / name} exists and no grammar_evo report"):
        write_run_report(out)
    assert mine.read_bytes() == b"my own notes\n\x00\xff"
    # refused before anything moved: no other report file appeared either (reading the store
    # leaves SQLite's -wal and -shm files)
    assert sorted(p.name for p in out.iterdir() if "sqlite-" not in p.name) == sorted(
        [name, STORE_NAME, LOCK_NAME]
    )


@pytest.mark.slow
def test_the_cli_run_refuses_to_write_over_a_users_report(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(
        'name = "t"\nseed = 1\noutput = "run"\n[problem]\nname = "toy"\n'
        "[termination]\ngenerations = 2\n[algorithm]\npop_size = 6\n"
        '[executor]\nkind = "serial"\n'
    )
    (tmp_path / "run").mkdir()
    report = tmp_path / "run" / "report.md"
    report.write_text("# my report\n")
    out = cli("run", config)
    assert out.returncode == 2
    assert f"{report} exists and no grammar_evo report wrote it" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1  # one line, no traceback
    assert report.read_text() == "# my report\n"
    assert (tmp_path / "run" / STORE_NAME).is_file()  # the run itself is stored


@pytest.mark.slow
def test_a_report_rewrites_its_own_files_but_not_edited_ones(tmp_path):
    out = tmp_path / "run"
    run_search(toy_config(out))
    md = write_run_report(out)
    assert (out / MANIFEST).is_file()
    tables = write_tables(out)
    write_run_report(out)  # its own files: replaced
    write_tables(out)
    md.write_text(md.read_text() + "\nmy remark\n")  # now the user's
    edited = digest(md)
    with pytest.raises(ConfigError, match="report.md exists"):
        write_run_report(out)
    assert digest(md) == edited
    (out / "front_shares.csv").write_text("mine\n")
    with pytest.raises(ConfigError, match="front_shares.csv exists"):
        write_tables(out)
    assert (out / "front_shares.csv").read_text() == "mine\n"
    assert all(p.exists() for p in tables)


# --- the output path


def test_output_paths_that_are_not_allowed(tmp_path):
    source = tmp_path / "configs" / "c.toml"
    source.parent.mkdir()
    source.write_text("")
    for output in (source.parent, tmp_path):  # output = "" or "." or "..": the config's own
        config = replace(toy_config(output), source=source)
        with pytest.raises(ConfigError, match=r"\[output\] .* holds the config file"):
            run_search(config)
    assert sorted(p.name for p in source.parent.iterdir()) == ["c.toml"]
    a_file = tmp_path / "file"
    a_file.write_text("x")
    for output in (a_file, a_file / "below"):
        with pytest.raises(ConfigError, match=rf"\[output\] .*{a_file} is a file"):
            run_search(toy_config(output))
    assert a_file.read_text() == "x"
    with pytest.raises(ConfigError, match=r"\[output\] .* holds the config file"):
        run_enumeration(replace(toy_config(source.parent), source=source))


def test_an_output_that_cannot_be_created(tmp_path, monkeypatch):
    def refuse(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "mkdir", refuse)
    with pytest.raises(ConfigError, match=r"\[output\] .*nowhere cannot be created: Permission"):
        run_search(toy_config(tmp_path / "nowhere"))


@pytest.mark.slow
@pytest.mark.parametrize("output", ['output = "."', 'output = ""', "--output"])
def test_the_cli_refuses_the_config_folder_as_output(tmp_path, output):
    config = tmp_path / "c.toml"
    line = "" if output == "--output" else output + "\n"
    config.write_text(
        f'name = "t"\nseed = 1\n{line}[problem]\nname = "toy"\n'
        '[termination]\ngenerations = 2\n[executor]\nkind = "serial"\n'
    )
    out = cli("run", config, *(["--output", tmp_path] if output == "--output" else []))
    assert out.returncode == 2 and "output" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"]


# --- one process per run directory


@pytest.mark.slow
def test_a_second_run_on_a_locked_directory_fails_fast_naming_the_holder(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    config = toy_config(out)
    with RunLock(out):
        with pytest.raises(
            ConfigError,
            match=rf"in use by process {os.getpid()} on host "
            rf"{socket.gethostname()}",
        ):
            run_search(config)
        with pytest.raises(ConfigError, match=f"in use by process {os.getpid()}"):
            run_search(config, resume=True)
        assert not (out / STORE_NAME).exists()  # the holder's directory is left alone
        assert lock_holder(out) == {"pid": os.getpid(), "host": socket.gethostname()}
    assert lock_holder(out) is None
    run_search(config)  # released: the directory can be used again
    (out / "enumeration").mkdir()
    with RunLock(out / "enumeration"), pytest.raises(ConfigError, match="in use by process"):
        run_enumeration(config)


@pytest.mark.slow
def test_another_process_holding_the_lock_is_named(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from grammar_evo.search.rundir import RunLock;"
            f"RunLock({str(out)!r}).acquire(); print('locked', flush=True); time.sleep(60)",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(ConfigError, match=rf"in use by process {holder.pid} on host"):
            run_search(toy_config(out))
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    # a lock left by a dead process is taken over
    assert lock_holder(out) is None
    r = run_search(toy_config(out))
    assert r.status == "completed"


def test_a_foreign_lock_file_is_not_overwritten(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / LOCK_NAME).write_text("my lock notes")
    with pytest.raises(ConfigError, match="is not a grammar_evo lock file"):
        run_search(toy_config(out))
    assert (out / LOCK_NAME).read_text() == "my lock notes"


# --- a store killed while being created


@pytest.mark.slow
def test_a_store_killed_during_creation_can_be_created_again(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    # what a kill in the middle of creating the store leaves: a partial file (and journal)
    partial = out / f".{STORE_NAME}.abc123{PARTIAL_SUFFIX}"
    partial.write_bytes(b"SQLite format 3\x00" + b"\x00" * 50)
    (out / f"{partial.name}-journal").write_bytes(b"\x00" * 10)
    assert not (out / STORE_NAME).exists()
    r = run_search(toy_config(out), resume=True)  # nothing to resume: a new run
    assert not r.resumed and r.status == "completed"
    assert not list(out.glob(f"*{PARTIAL_SUFFIX}*"))


@pytest.mark.slow
def test_creation_failing_midway_leaves_no_store(tmp_path, monkeypatch):
    import grammar_evo.search.store as store_module

    def broken(con, columns, row):
        con.execute("CREATE TABLE run (id INTEGER)")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(store_module, "_build", broken)
    out = tmp_path / "run"
    with pytest.raises(OSError, match="No space left"):
        run_search(toy_config(out))
    assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
    monkeypatch.undo()
    assert run_search(toy_config(out)).status == "completed"


# --- a session that ends by an error


@dataclass(frozen=True)
class BadValue:
    """The toy evaluator, but its fifth design's metric is not a number (the run's code, not
    the evaluator, fails on it: it is not a design's invalidity)."""

    inner: object
    counter: Path

    def evaluate(self, mesh):
        n = int(self.counter.read_text() or 0) + 1 if self.counter.exists() else 1
        self.counter.write_text(str(n))
        evaluation = self.inner.evaluate(mesh)
        if n == 5:
            return replace(evaluation, metrics={**evaluation.metrics, "faces": object()})
        return evaluation


def test_a_run_that_fails_midway_is_recorded_as_failed(tmp_path):
    toy = get_problem("toy", teeth=4)
    problem = DesignProblem(
        "toy", toy.space, BadValue(toy.evaluator, tmp_path / "n"), toy.objectives
    )
    out = tmp_path / "run"
    with pytest.raises(TypeError):
        run_search(toy_config(out, generations=5), problem=problem)
    run = read_table(out, "run").iloc[0]
    assert run["status"] == "failed"
    assert run["stop_reason"].startswith("TypeError: float() argument must be")
    assert run["ended"] is not None
    designs = read_table(out, "designs")
    assert len(designs) == 4 == run["unique_designs"]  # what was committed before stays
    assert lock_holder(out) is None  # and the lock is released


@pytest.mark.slow
def test_an_enumeration_that_fails_is_recorded_as_failed(tmp_path):
    toy = get_problem("toy", teeth=3)
    problem = DesignProblem(
        "toy", toy.space, BadValue(toy.evaluator, tmp_path / "n"), toy.objectives
    )
    config = toy_config(tmp_path / "out")
    with pytest.raises(TypeError):
        run_enumeration(config, problem=problem)
    run = read_table(tmp_path / "out" / "enumeration", "run").iloc[0]
    assert run["status"] == "failed" and run["stop_reason"].startswith("TypeError")
    assert len(read_table(tmp_path / "out" / "enumeration", "designs")) == 4


def test_a_forked_worker_does_not_keep_the_lock(tmp_path):
    lock = RunLock(tmp_path).acquire()
    ready, started = os.pipe()
    child = os.fork()
    if child == 0:  # a worker process, forked while the lock is held
        os.write(started, b"x")  # fork's hooks have run by now
        time.sleep(30)
        os._exit(0)
    os.close(started)
    try:
        assert os.read(ready, 1) == b"x"
        assert lock_holder(tmp_path) == {"pid": os.getpid(), "host": socket.gethostname()}
        lock.release()
        assert lock_holder(tmp_path) is None  # the worker holds no copy of it
    finally:
        os.kill(child, signal.SIGKILL)
        os.waitpid(child, 0)
        os.close(ready)
