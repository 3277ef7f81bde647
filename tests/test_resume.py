"""Resume: a run killed with SIGKILL mid-run continues with --resume and ends exactly as an
uninterrupted run with the same seed, recomputing only what was in flight; a resume may
lengthen the termination but not shorten it, and the run row always agrees with the stored
data."""

import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from grammar_evo.config import TerminationConfig, load_config
from grammar_evo.errors import ConfigError
from grammar_evo.search import run_search
from grammar_evo.search.rundir import lock_holder
from grammar_evo.search.store import STORE_NAME, read_table, store_contents

ROOT = Path(__file__).resolve().parents[1]
CONFIG = """
name = "slow"
seed = 3
output = "{output}"
[problem]
name = "toy"
params = {{ teeth = 4, delay = {delay} }}
[algorithm]
pop_size = 6
[termination]
generations = {generations}
[executor]
kind = "{executor}"
"""


def write_config(tmp_path, name, output, delay=0.05, generations=8, executor="serial"):
    path = tmp_path / f"{name}.toml"
    path.write_text(
        CONFIG.format(output=output, delay=delay, generations=generations, executor=executor)
    )
    return path


def cli(*args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "grammar_evo.cli", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        **kwargs,
    )


def stored_designs(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1) as con:
            return con.execute("SELECT COUNT(*) FROM designs").fetchone()[0]
    except sqlite3.OperationalError:  # the tables are not created yet
        return 0


GATE = 6  # evaluations let through before the killed run's evaluator blocks


@pytest.mark.slow
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    killed = write_config(tmp_path, "killed", "killed", delay=0, executor="process")
    db = tmp_path / "killed" / STORE_NAME
    gate = tmp_path / "gate"
    gate.mkdir()
    # the first GATE evaluations complete and every later one blocks, so the kill comes with
    # exactly GATE designs committed and the run unable to finish, however slow the machine;
    # a session of its own, so that SIGKILL takes the worker processes down too, like a crash
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "tests" / "gated_run.py"), str(killed), str(gate), str(GATE)],
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 120  # a safety net only: the wait ends on the count
    while stored_designs(db) < GATE and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, proc.stderr.read().decode()
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stdout.close()
    proc.stderr.close()
    assert stored_designs(db) == GATE
    assert read_table(db.parent, "run").iloc[0]["status"] == "running"
    # the dead run's lock is no one's: the report says it was killed, a resume takes it over
    assert lock_holder(db.parent) is None
    assert cli("report", db.parent).returncode == 0
    assert "no process runs it: it was killed" in (db.parent / "report.md").read_text()

    resumed = cli("run", killed, "--resume", "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    calls, reused = map(
        int, re.search(r"(\d+) evaluated in this session, (\d+) reused", resumed.stdout).groups()
    )
    # every committed evaluation is reused; only the rest is computed
    assert reused == GATE
    run_search(load_config(write_config(tmp_path, "reference", "reference", delay=0)))
    a, b = store_contents(tmp_path / "killed"), store_contents(tmp_path / "reference")
    assert calls + reused == len(a["designs"]) > GATE
    assert a == b
    assert read_table(tmp_path / "killed", "run").iloc[0]["sessions"] == 2


@pytest.mark.slow
def test_resume_extends_a_finished_run(tmp_path):
    short = load_config(write_config(tmp_path, "short", "short", delay=0, generations=2))
    run_search(short)
    longer = replace(short, termination=TerminationConfig(generations=5))
    r = run_search(longer, resume=True)
    assert r.resumed and r.generations == 5
    run_search(replace(longer, output=tmp_path / "straight"))
    assert store_contents(tmp_path / "short") == store_contents(tmp_path / "straight")
    # resuming a finished run changes nothing
    run_search(longer, resume=True)
    assert store_contents(tmp_path / "short") == store_contents(tmp_path / "straight")


@pytest.mark.slow
def test_resume_refuses_another_search(tmp_path):
    path = write_config(tmp_path, "a", "a", delay=0, generations=2)
    assert cli("run", path, "--quiet").returncode == 0
    path.write_text(path.read_text().replace("pop_size = 6", "pop_size = 8"))
    out = cli("run", path, "--resume", "--quiet")
    assert out.returncode == 2
    assert "cannot resume" in out.stderr and "algorithm" in out.stderr
    with pytest.raises(ConfigError, match="only termination and executor may change"):
        run_search(load_config(path), resume=True)


def test_resume_without_a_store_starts_a_run(tmp_path):
    config = load_config(write_config(tmp_path, "fresh", "fresh", delay=0, generations=2))
    r = run_search(config, resume=True)
    assert not r.resumed and r.generations == 2


@pytest.mark.slow
def test_resume_refuses_to_shorten_a_run_and_leaves_it_as_it_was(tmp_path):
    config = load_config(write_config(tmp_path, "long", "long", delay=0, generations=5))
    run_search(config)
    db = tmp_path / "long" / STORE_NAME
    before = db.read_bytes()
    for shorter in (TerminationConfig(generations=3), TerminationConfig(unique_evaluations=2)):
        with pytest.raises(
            ConfigError,
            match=r"cannot resume .* the run would stop at "
            r"generation \d, but the store holds 5 generations .* a run cannot "
            "be shortened",
        ):
            run_search(replace(config, termination=shorter), resume=True)
    assert db.read_bytes() == before
    run = read_table(tmp_path / "long", "run").iloc[0]
    assert (run["status"], run["generations"], run["sessions"]) == ("completed", 5, 1)
    assert run["config"]["termination"]["generations"] == 5


@pytest.mark.slow
def test_a_longer_termination_updates_the_run_row_and_the_report(tmp_path):
    from analysis.run_report import write_run_report

    config = load_config(write_config(tmp_path, "grow", "grow", delay=0, generations=2))
    run_search(config)
    r = run_search(replace(config, termination=TerminationConfig(generations=4)), resume=True)
    run = read_table(r.run_dir, "run").iloc[0]
    designs = read_table(r.run_dir, "designs")
    generations = read_table(r.run_dir, "generations")
    assert run["config"]["termination"]["generations"] == 4
    assert run["generations"] == len(generations) == 4 and run["sessions"] == 2
    assert run["unique_designs"] == len(designs) == generations["unique_designs"].iloc[-1]
    assert run["stop_reason"] == "4 generations reached"
    report = write_run_report(r.run_dir).read_text()
    assert "| termination | generations = 4 |" in report
    assert f"| unique designs evaluated | {len(designs)} |" in report


def test_a_killed_run_resumed_with_an_earlier_end_is_refused(tmp_path):
    """Designs stored past the last completed generation (in flight at the kill) count as
    stored data too: a termination that stops before them would leave the row short."""
    config = load_config(write_config(tmp_path, "k", "k", delay=0, generations=2))
    run_search(config)
    with sqlite3.connect(tmp_path / "k" / STORE_NAME) as con:  # generation 2 never completed
        con.execute("DELETE FROM generations WHERE generation = 2")
        con.execute("UPDATE run SET status = 'running'")
    with pytest.raises(
        ConfigError,
        match="the run would stop at generation 1, but the store holds 1 generations and",
    ):
        run_search(replace(config, termination=TerminationConfig(generations=1)), resume=True)
    r = run_search(config, resume=True)
    assert r.generations == 2 and r.status == "completed"
