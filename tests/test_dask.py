"""Evaluation on Dask distributed (a LocalCluster here): the same results as serial, with the
cache and the store in the driving process."""

from dataclasses import replace

import pytest

from grammar_evo.config import ExecutorConfig, parse_config
from grammar_evo.search import run_search
from grammar_evo.search.executors import DaskExecutor
from grammar_evo.search.store import read_table, store_contents

distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c:
        yield c


def config(tmp_path, name):
    return parse_config({"name": "d", "seed": 2, "output": str(tmp_path / name),
                         "problem": {"name": "toy", "params": {"teeth": 4}},
                         "algorithm": {"pop_size": 6}, "termination": {"generations": 4},
                         "executor": {"kind": "serial"}})


def test_dask_matches_serial(tmp_path, cluster):
    serial = run_search(config(tmp_path, "serial"))
    with distributed.Client(cluster) as client:
        dask = run_search(config(tmp_path, "dask"), executor=DaskExecutor(client=client))
    assert dask.evaluator_calls == serial.evaluator_calls == serial.unique_designs
    assert store_contents(tmp_path / "dask") == store_contents(tmp_path / "serial")


def test_dask_from_the_scheduler_address(tmp_path, cluster):
    serial = run_search(config(tmp_path, "serial"))
    dask_config = replace(config(tmp_path, "dask"),
                          executor=ExecutorConfig("dask", None, cluster.scheduler_address))
    dask = run_search(dask_config)
    assert dask.front == serial.front
    assert store_contents(tmp_path / "dask") == store_contents(tmp_path / "serial")


def test_cli_scheduler_option(tmp_path, cluster, capsys):
    from grammar_evo.cli import main

    path = tmp_path / "c.toml"
    path.write_text('[problem]\nname = "toy"\n[termination]\ngenerations = 2\n'
                    '[executor]\nkind = "serial"\n')
    assert main(["run", str(path), "--scheduler", cluster.scheduler_address, "--quiet"]) == 0
    assert "unique designs evaluated" in capsys.readouterr().out
    run = read_table(tmp_path / "out" / "c", "run").iloc[0]
    assert run["executor"] == {"kind": "dask", "workers": None,
                               "scheduler": cluster.scheduler_address}
