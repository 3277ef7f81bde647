"""The command line: run, enumerate, report, compare (and demo), their help, summaries and
exit codes."""

import re

import pandas as pd
import pytest

from grammar_evo.cli import main
from grammar_evo.design.registry import get_problem
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.store import read_table

TOY = """
name = "cli"
{seeds}
[problem]
name = "toy"
params = {params}
[algorithm]
pop_size = 6
[termination]
generations = 3
[executor]
kind = "serial"
"""


def write(tmp_path, text=None, params="{ teeth = 3 }", seeds="seed = 1"):
    path = tmp_path / "cli.toml"
    path.write_text(text if text is not None else TOY.format(params=params, seeds=seeds))
    return path


@pytest.mark.parametrize("command", [[], ["run"], ["enumerate"], ["report"], ["compare"], ["demo"]])
def test_help(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert "usage: grammar-evo" in out
    if command in (["run"], ["enumerate"], ["compare"]):
        assert "--resume" in out and "--scheduler" in out and "--workers" in out
    if command == ["compare"]:
        assert "--seeds N" in out


@pytest.mark.slow
def test_run_prints_a_summary_and_writes_the_store_and_report(tmp_path, capsys):
    assert main(["run", str(write(tmp_path)), "--quiet"]) == 0
    out = capsys.readouterr().out
    for words in ("unique designs evaluated:", "front:", "store:", "report:", "pymoo n_eval"):
        assert words in out
    run_dir = tmp_path / "out" / "cli"
    assert (run_dir / "results.sqlite").is_file() and (run_dir / "report.md").is_file()
    assert (run_dir / "front.csv").is_file() and (run_dir / "designs.csv").is_file()
    # running again would overwrite: refused with a hint
    assert main(["run", str(write(tmp_path)), "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["run", str(write(tmp_path)), "--quiet", "--resume"]) == 0


@pytest.mark.slow
def test_seeds_and_overrides(tmp_path, capsys):
    path = write(tmp_path, seeds="seeds = [1, 2]")
    assert (
        main(["run", str(path), "--quiet", "--seed", "2", "--output", str(tmp_path / "elsewhere")])
        == 0
    )
    assert (tmp_path / "elsewhere" / "seed-2" / "results.sqlite").is_file()
    assert not (tmp_path / "out").exists()
    capsys.readouterr()
    assert main(["report", str(tmp_path / "elsewhere")]) == 0
    assert "seed-2" in capsys.readouterr().out
    assert main(["run", str(path), "--quiet", "--seed", "7"]) == 2
    assert "not one of the config's seeds" in capsys.readouterr().err
    assert main(["run", str(path), "--quiet", "--executor", "serial", "--workers", "2"]) == 2
    assert "--workers applies only to the process executor" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (
            TOY.format(params="{}", seeds="").replace("generations", "generation"),
            ["[termination]", "'generation'", "allowed keys"],
        ),
        (
            TOY.format(params="{}", seeds="").replace('kind = "serial"', 'kind = "cloud"'),
            ["[executor] kind", "serial, process, dask"],
        ),
        (
            TOY.format(params="{}", seeds="").replace('name = "toy"', 'name = "bridge"'),
            ["problem must be one of", "'bridge'"],
        ),
        (TOY.format(params="{ size = 3 }", seeds=""), ["problem 'toy': bad parameters"]),
        ("[problem\n", ["not valid TOML"]),
    ],
)
def test_bad_configs_exit_2_naming_the_key(tmp_path, capsys, text, words):
    assert main(["run", str(write(tmp_path, text)), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("grammar-evo: error:")
    for word in words:
        assert word in err


def test_missing_inputs_exit_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "absent.toml")]) == 2
    assert main(["report", str(tmp_path)]) == 2
    assert "no results store" in capsys.readouterr().err


@pytest.mark.slow
def test_enumerate_writes_the_store_and_the_tables(tmp_path, capsys):
    assert main(["enumerate", str(write(tmp_path, params="{}")), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "enumerated 1024 genomes, 4 unique designs (4 valid)" in out
    run_dir = tmp_path / "out" / "cli" / "enumeration"
    designs = read_table(run_dir, "designs")
    assert set(designs["key"]) == set(decode_all(get_problem("toy").space).genomes)
    for name in ("paper_table", "front_shares"):
        assert (run_dir / f"{name}.csv").is_file()
        assert (run_dir / f"{name}.md").read_text().startswith("|")
    run = read_table(run_dir, "run").iloc[0]
    # 1024 genomes: 4 designs from 736 genomes, 288 invalid (counted independently)
    assert run["kind"] == "enumeration" and sum(run["invalid"].values()) == 288
    assert len(read_table(run_dir, "genomes")) == 1024 - 288


@pytest.mark.slow
def test_report(tmp_path, capsys):
    assert main(["run", str(write(tmp_path)), "--quiet"]) == 0
    run_dir = tmp_path / "out" / "cli"
    (run_dir / "report.md").unlink()
    capsys.readouterr()
    assert main(["report", str(run_dir)]) == 0
    assert "report:" in capsys.readouterr().out
    text = (run_dir / "report.md").read_text()
    assert text.startswith("# Search of problem toy, seed 1")
    assert "## Front" in text and "## Generations" in text
    assert (run_dir / "report.html").is_file()
    for name in ("designs", "front", "generations", "run_summary"):
        assert not pd.read_csv(run_dir / f"{name}.csv").empty


@pytest.mark.slow
def test_compare(tmp_path, capsys):
    path = write(tmp_path, params="{}")
    assert main(["compare", str(path), "--quiet", "--seeds", "2"]) == 0
    out = capsys.readouterr().out
    assert "2 seeds, 4 designs enumerated, budget" in out
    for method in ("nsga2", "random", "enumeration"):
        assert f"  {method}: recall " in out
    assert "report: " in out
    out_dir = tmp_path / "out" / "cli" / "comparison"
    assert (out_dir / "report.html").is_file() and (out_dir / "report.md").is_file()
    for method in ("nsga2", "random"):
        for seed in (1, 2):
            assert (out_dir / method / f"seed-{seed}" / "results.sqlite").is_file()
    # stored runs: refused without --resume, reused with it
    assert main(["compare", str(path), "--quiet", "--seeds", "2"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["compare", str(path), "--quiet", "--seeds", "2", "--resume"]) == 0
    assert main(["compare", str(path), "--quiet", "--seeds", "0"]) == 2
    assert "--seeds must be at least 1" in capsys.readouterr().err


def test_demo_describes_a_3_by_2_grid(capsys):
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    # by hand: 12 vertices, 6 faces, 3 strips of 2 faces (columns) and 2 of 3 (rows), the 4
    # corners of valence 2; deleting a column leaves 4 faces, a row 3, each density only
    assert "(12 vertices, 6 faces, 0 poles, 1 boundaries): 5 strips, Euler characteristic 1" in out
    strips = re.findall(r"^ +\d+: (\d+) faces, open, ends boundary.boundary$", out, re.M)
    assert sorted(map(int, strips)) == [2, 2, 2, 3, 3]
    assert len(re.findall(r"^ +\d+: valence 2, boundary$", out, re.M)) == 4
    deletions = re.findall(
        r"^ +\d+: -> (\d+) faces, 4 strips, 4 singularities; density only$", out, re.M
    )
    assert sorted(map(int, deletions)) == [3, 3, 4, 4, 4]


@pytest.mark.slow
@pytest.mark.parametrize("unbuffered", [False, True])
def test_output_into_a_closed_pipe_ends_quietly(unbuffered):
    # `grammar-evo demo | head -1`, with the reader gone before anything is written; buffered,
    # the output meets the closed pipe only when it is flushed
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = "1"
    read, write = os.pipe()
    os.close(read)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "grammar_evo.cli", "demo"],
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            env=env,
        )
    finally:
        os.close(write)
    assert done.stderr == ""  # no traceback, no "Exception ignored"
    assert done.returncode == 141
