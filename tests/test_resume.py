"""Resume: a run killed with SIGKILL mid-run continues with --resume and ends exactly as an
uninterrupted run with the same seed, recomputing only what was in flight."""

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
    path.write_text(CONFIG.format(output=output, delay=delay, generations=generations,
                                  executor=executor))
    return path


def cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "grammar_evo.cli", *map(str, args), "--quiet"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120, **kwargs)


def stored_designs(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1) as con:
            return con.execute("SELECT COUNT(*) FROM designs").fetchone()[0]
    except sqlite3.OperationalError:  # the tables are not created yet
        return 0


def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    killed = write_config(tmp_path, "killed", "killed", executor="process")
    db = tmp_path / "killed" / STORE_NAME
    # a session of its own, so that SIGKILL takes the worker processes down too, like a crash
    proc = subprocess.Popen([sys.executable, "-m", "grammar_evo.cli", "run", str(killed),
                             "--quiet", "--workers", "2"], cwd=ROOT, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while stored_designs(db) < 6 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stdout.close()
    proc.stderr.close()
    committed = stored_designs(db)
    assert committed >= 6
    assert read_table(db.parent, "run").iloc[0]["status"] == "running"

    resumed = cli("run", killed, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    calls, reused = map(int, re.search(r"(\d+) evaluated in this session, (\d+) reused",
                                       resumed.stdout).groups())
    # every committed evaluation is reused; only the rest is computed
    assert reused == committed
    run_search(load_config(write_config(tmp_path, "reference", "reference")))
    a, b = store_contents(tmp_path / "killed"), store_contents(tmp_path / "reference")
    assert calls + reused == len(a["designs"])
    assert a == b
    assert read_table(tmp_path / "killed", "run").iloc[0]["sessions"] == 2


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


def test_resume_refuses_another_search(tmp_path):
    path = write_config(tmp_path, "a", "a", delay=0, generations=2)
    assert cli("run", path).returncode == 0
    path.write_text(path.read_text().replace("pop_size = 6", "pop_size = 8"))
    out = cli("run", path, "--resume")
    assert out.returncode == 2
    assert "cannot resume" in out.stderr and "algorithm" in out.stderr
    with pytest.raises(ConfigError, match="only termination and executor may change"):
        run_search(load_config(path), resume=True)


def test_resume_without_a_store_starts_a_run(tmp_path):
    config = load_config(write_config(tmp_path, "fresh", "fresh", delay=0, generations=2))
    r = run_search(config, resume=True)
    assert not r.resumed and r.generations == 2
