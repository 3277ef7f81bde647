"""Evaluation on Dask distributed (a LocalCluster here): the same results as serial, with the
cache and the store in the driving process; bad or unreachable schedulers and clusters without
workers fail within their timeouts, with the reason."""

import socket
import time
from dataclasses import replace

import pytest

from grammar_evo.config import ExecutorConfig, parse_config
from grammar_evo.errors import ConfigError, ExecutorError
from grammar_evo.search import run_search
from grammar_evo.search.executors import DaskExecutor, make_executor, scheduler_address
from grammar_evo.search.store import read_table, store_contents

distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


def config(tmp_path, name):
    return parse_config(
        {
            "name": "d",
            "seed": 2,
            "output": str(tmp_path / name),
            "problem": {"name": "toy", "params": {"teeth": 4}},
            "algorithm": {"pop_size": 6},
            "termination": {"generations": 4},
            "executor": {"kind": "serial"},
        }
    )


@pytest.mark.slow
def test_dask_matches_serial(tmp_path, cluster):
    serial = run_search(config(tmp_path, "serial"))
    with distributed.Client(cluster) as client:
        dask = run_search(config(tmp_path, "dask"), executor=DaskExecutor(client=client))
    assert dask.evaluator_calls == serial.evaluator_calls == serial.unique_designs
    assert store_contents(tmp_path / "dask") == store_contents(tmp_path / "serial")


@pytest.mark.slow
def test_dask_from_the_scheduler_address(tmp_path, cluster):
    serial = run_search(config(tmp_path, "serial"))
    dask_config = replace(
        config(tmp_path, "dask"), executor=ExecutorConfig("dask", None, cluster.scheduler_address)
    )
    dask = run_search(dask_config)
    assert dask.front == serial.front
    assert store_contents(tmp_path / "dask") == store_contents(tmp_path / "serial")


@pytest.mark.slow
def test_cli_scheduler_option(tmp_path, cluster, capsys):
    from grammar_evo.cli import main

    path = tmp_path / "c.toml"
    path.write_text(
        '[problem]\nname = "toy"\n[termination]\ngenerations = 2\n[executor]\nkind = "serial"\n'
    )
    assert main(["run", str(path), "--scheduler", cluster.scheduler_address, "--quiet"]) == 0
    assert "unique designs evaluated" in capsys.readouterr().out
    run = read_table(tmp_path / "out" / "c", "run").iloc[0]
    assert run["executor"] == {
        "kind": "dask",
        "workers": None,
        "scheduler": cluster.scheduler_address,
        "timeout": 10.0,
        "worker_timeout": 60.0,
    }


@pytest.mark.parametrize(
    "address, full",
    [
        ("tcp://10.0.0.7:8786", "tcp://10.0.0.7:8786"),
        ("tls://scheduler.example.org:8786", "tls://scheduler.example.org:8786"),
        ("node-3:8786", "tcp://node-3:8786"),
        ("tcp://[::1]:8786", "tcp://[::1]:8786"),
    ],
)
def test_scheduler_address_forms(address, full):
    assert scheduler_address(address) == full


@pytest.mark.parametrize(
    "address, reason",
    [
        ("http://localhost:8786", "must be tcp:// or tls://, not http://"),
        ("not an address", "needs a port"),
        ("tcp://localhost", "needs a port"),
        ("localhost:0", "needs a port from 1 to 65535"),
        ("localhost:70000", "needs a port from 1 to 65535"),
        ("tcp://:8786", "'' is not a host name"),
        ("tcp://two words:8786", "'two words' is not a host name"),
        ("  ", "is empty"),
    ],
)
def test_bad_addresses_are_refused_before_connecting(address, reason, monkeypatch):
    def connect(address, **kwargs):
        raise AssertionError(f"a connection to {address!r} was tried")

    # a client that cannot connect stands in for distributed's: a bad address never reaches it
    monkeypatch.setattr(distributed, "Client", connect)
    with pytest.raises(AssertionError, match="tcp://10.0.0.7:8786"):
        make_executor("dask", scheduler="10.0.0.7:8786", timeout=30)
    with pytest.raises(ConfigError, match="Dask scheduler address") as err:
        make_executor("dask", scheduler=address, timeout=30)
    assert reason in str(err.value) and repr(address) in str(err.value)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_an_unreachable_scheduler_fails_within_the_config_timeout(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"  # nothing listens there
    dask_config = replace(
        config(tmp_path, "dask"), executor=ExecutorConfig("dask", None, address, timeout=1.0)
    )
    start = time.monotonic()
    with pytest.raises(ConfigError, match="cannot reach the Dask scheduler") as err:
        run_search(dask_config)
    assert time.monotonic() - start < 5
    assert address in str(err.value) and "[executor] timeout" in str(err.value)


def test_cli_reports_a_bad_scheduler_without_a_traceback(tmp_path, capsys):
    from grammar_evo.cli import main

    path = tmp_path / "c.toml"
    path.write_text('[problem]\nname = "toy"\n[termination]\ngenerations = 2\n')
    assert main(["run", str(path), "--scheduler", "http://localhost:8786", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "grammar-evo: error:" in err and "http://" in err and "Traceback" not in err


@pytest.mark.slow
def test_the_scheduler_option_keeps_the_config_timeout(tmp_path, capsys):
    from grammar_evo.cli import main

    path = tmp_path / "c.toml"
    path.write_text(
        '[problem]\nname = "toy"\n[termination]\ngenerations = 2\n[executor]\n'
        f'kind = "dask"\nscheduler = "tcp://127.0.0.1:{free_port()}"\ntimeout = 1\n'
    )
    start = time.monotonic()
    assert main(["run", str(path), "--scheduler", f"127.0.0.1:{free_port()}", "--quiet"]) == 2
    assert time.monotonic() - start < 5
    assert "within 1 s" in capsys.readouterr().err


@pytest.mark.parametrize(
    "executor, message",
    [
        ({"kind": "dask", "timeout": 0}, "[executor] timeout must be a positive"),
        ({"kind": "dask", "worker_timeout": -5}, "[executor] worker_timeout must be a positive"),
        ({"kind": "dask", "timeout": "soon"}, "[executor] timeout must be seconds"),
        ({"kind": "process", "timeout": 5}, "timeout applies only to kind = 'dask'"),
    ],
)
def test_bad_timeouts_are_refused_with_the_key(tmp_path, executor, message):
    data = {
        "name": "d",
        "problem": {"name": "toy"},
        "termination": {"generations": 1},
        "executor": executor,
    }
    with pytest.raises(ConfigError) as err:
        parse_config(data)
    assert message in str(err.value)


def test_timeouts_from_the_config():
    data = {
        "name": "d",
        "problem": {"name": "toy"},
        "termination": {"generations": 1},
        "executor": {"kind": "dask", "timeout": "5s", "worker_timeout": "2m"},
    }
    executor = parse_config(data).executor
    assert (executor.timeout, executor.worker_timeout) == (5.0, 120.0)


def test_a_cluster_without_workers_fails_after_the_worker_timeout():
    with (
        distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as c,
        distributed.Client(c) as client,
    ):
        executor = DaskExecutor(client=client, worker_timeout=0.5)
        start = time.monotonic()
        with pytest.raises(ExecutorError, match="no worker for 0.5 s") as err:
            executor.map(abs, [1, -2, 3])
        assert time.monotonic() - start < 5
        assert "3 of 3 tasks were unfinished" in str(err.value)


@pytest.mark.slow
def test_losing_every_worker_fails_after_the_worker_timeout():
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
        ) as c,
        distributed.Client(c) as client,
    ):
        executor = DaskExecutor(client=client, worker_timeout=0.5)
        results = executor.imap(time.sleep, [0.05] + [0.3] * 20)
        next(results)
        c.scale(0)  # every worker leaves while tasks remain
        start = time.monotonic()
        with pytest.raises(ExecutorError, match="no worker"):
            list(results)
        assert time.monotonic() - start < 5


@pytest.mark.slow
def test_slow_tasks_on_live_workers_are_not_a_lost_cluster():
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
        ) as c,
        distributed.Client(c) as client,
    ):
        # each task takes longer than worker_timeout, but a worker is there all along
        executor = DaskExecutor(client=client, worker_timeout=0.3)
        assert executor.map(time.sleep, [0.8, 0.8]) == [None, None]
