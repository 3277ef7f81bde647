"""Progress where stderr is not a terminal: one log line per generation with the counts the
store keeps, the evaluation rate and the time left worked out by hand on a fake clock."""

import re
import sys

import pytest

from grammar_evo.config import parse_config
from grammar_evo.search import run_search
from grammar_evo.search.progress import BarProgress, LogProgress, Progress, make_progress
from grammar_evo.search.store import read_table

LINE = re.compile(
    r"\[(?P<label>[^\]]+)\] generation (?P<n>\d+)/3: (?P<unique>\d+) unique, "
    r"(?P<valid>\d+) valid, (?P<front>\d+) front designs; [0-9.e+]+ "
    r"evaluations/s; time left \d+:\d\d:\d\d$"
)


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


@pytest.mark.slow
def test_a_search_logs_one_line_per_generation_when_stderr_is_no_terminal(tmp_path, capsys):
    progress = make_progress()  # capsys: stderr is not a terminal
    assert isinstance(progress, LogProgress)
    config = parse_config(
        {
            "name": "log",
            "seed": 1,
            "output": str(tmp_path),
            "executor": {"kind": "serial"},
            "problem": {"name": "toy", "params": {"teeth": 4}},
            "algorithm": {"pop_size": 4},
            "termination": {"generations": 3},
        }
    )
    result = run_search(config, progress=progress)
    lines = capsys.readouterr().err.splitlines()
    gens = read_table(result.run_dir, "generations")
    assert len(lines) == len(gens) == 3
    for line, row in zip(lines, gens.itertuples(), strict=True):
        match = LINE.match(line)
        assert match, line
        assert match["label"] == "log seed 1"
        assert (
            int(match["n"]),
            int(match["unique"]),
            int(match["valid"]),
            int(match["front"]),
        ) == (row.generation, row.unique_designs, row.valid_designs, row.front_size)


def test_rate_and_time_left_on_a_fake_clock(capsys):
    clock = Clock()
    log = LogProgress(clock)
    log.start("run", generations=10)
    for _ in range(4):
        log.evaluated()
    clock.now = 20.0
    log.generation(2, 4, 3, 1)
    # 4 evaluations in 20 s; one generation took 20 s and 8 are left: 160 s
    assert capsys.readouterr().err == (
        "[run] generation 2/10: 4 unique, 3 valid, 1 front "
        "designs; 0.2 evaluations/s; time left 0:02:40\n"
    )
    clock.now = 40.0  # two generations in 40 s, 7 left: 140 s
    log.generation(3, 4, 3, 1)
    assert capsys.readouterr().err.endswith("0.1 evaluations/s; time left 0:02:20\n")
    log.start("run", evaluations=100)
    for _ in range(20):
        log.evaluated()
    clock.now = 50.0  # 20 evaluations in 10 s: 80 more take 40 s
    log.generation(1, 20, 20, 2)
    assert capsys.readouterr().err.endswith("2 evaluations/s; time left 0:00:40\n")
    log.start("run")
    clock.now = 51.0
    log.generation(1, 1, 1, 1)
    assert capsys.readouterr().err.endswith("time left unknown\n")


def test_an_enumeration_logs_each_tenth_of_its_evaluations(capsys):
    clock = Clock()
    log = LogProgress(clock)
    log.start("enum", None, 20)
    for _ in range(20):
        clock.now += 0.5
        log.evaluated()
    lines = capsys.readouterr().err.splitlines()
    assert [line.split(" evaluations;")[0] for line in lines] == [
        f"[enum] {k}/20" for k in range(2, 21, 2)
    ]
    assert lines[4] == "[enum] 10/20 evaluations; 2 evaluations/s; time left 0:00:05"


def test_bars_on_a_terminal_and_silence_when_quiet(monkeypatch):
    assert type(make_progress(quiet=True)) is Progress
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert isinstance(make_progress(), BarProgress)
