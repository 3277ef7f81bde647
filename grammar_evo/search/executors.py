"""Executors: where tasks run (in process, on local processes, on a Dask cluster).

Every executor maps a picklable callable over items and yields ``(index, result)`` pairs as
tasks complete, so the caller can store each result as soon as it exists. Results are pure
functions of their items, so the executor never changes them: only the order of completion
differs, and callers sort by index where order matters.
"""

from __future__ import annotations

import multiprocessing
import os
import re
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from functools import partial
from typing import Any

from grammar_evo.config import ExecutorConfig
from grammar_evo.errors import ConfigError, ExecutorError
from grammar_evo.runtime import end_with_parent, keep_freed_memory, single_blas_thread, tuned_call

CONNECT_TIMEOUT = ExecutorConfig.timeout
"""Default seconds to wait for a Dask scheduler to answer (``[executor] timeout``)."""
WORKER_TIMEOUT = ExecutorConfig.worker_timeout
"""Default seconds a Dask run waits with no worker before it fails (``[executor]
worker_timeout``)."""


class Executor(ABC):
    """Maps a callable over items, yielding ``(index, result)`` as tasks complete."""

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(items[index]))`` for every item, in completion order."""
        if not items:
            return iter(())
        return self._do(fn, items)

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
        """Return ``[fn(item) for item in items]`` in item order."""
        out: list[Any] = [None] * len(items)
        for i, result in self.imap(fn, items):
            out[i] = result
        return out

    @abstractmethod
    def _do(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Run the tasks."""

    def close(self) -> None:  # noqa: B027 - executors without workers have nothing to release
        """Release workers (a no-op where there are none)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class SerialExecutor(Executor):
    """Runs tasks one after the other in this process (which the caller tunes, if it wants,
    with :func:`grammar_evo.runtime.keep_freed_memory`)."""

    def _do(self, fn, items):
        for i, item in enumerate(items):
            yield i, fn(item)


class ProcessExecutor(Executor):
    """Runs tasks on local worker processes (default: one per core)."""

    def __init__(self, workers: int | None = None, max_pending: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        if self.workers < 1:
            raise ConfigError(f"executor workers must be at least 1, got {workers}")
        # bounding the tasks in flight keeps memory flat on long streams
        self.max_pending = max_pending or 4 * self.workers
        self._pool: ProcessPoolExecutor | None = None

    def _ensure_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            context = multiprocessing.get_context()
            # a forkserver's workers are its children, not ours: they watch whoever their
            # parent is (the forkserver ends with this process)
            parent = None if context.get_start_method() == "forkserver" else os.getpid()
            # the kernel's signal follows the thread that starts the workers: only the main
            # thread is sure to live as long as the pool
            kernel_signal = threading.current_thread() is threading.main_thread()
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=context,
                initializer=_worker_setup,
                initargs=(parent, kernel_signal),
            )
        return self._pool

    def _do(self, fn, items):
        pool = self._ensure_pool()
        pending = {}
        it = iter(enumerate(items))
        exhausted = False
        while pending or not exhausted:
            while not exhausted and len(pending) < self.max_pending:
                try:
                    i, item = next(it)
                except StopIteration:
                    exhausted = True
                    break
                pending[pool.submit(fn, item)] = i
            if not pending:
                break
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                yield pending.pop(future), future.result()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None


def _worker_setup(parent: int | None, kernel_signal: bool) -> None:
    """Tune a process-pool worker, and have it end with the process that owns the pool."""
    end_with_parent(parent, kernel_signal=kernel_signal)
    keep_freed_memory()
    single_blas_thread()


_HOST = re.compile(r"[A-Za-z0-9_]([A-Za-z0-9_.-]*[A-Za-z0-9_])?|\[[0-9A-Fa-f:.]+\]")


def scheduler_address(address: str) -> str:
    """Return a Dask scheduler address in full (``tcp://host:port``), checked for its form.

    Accepted: ``tcp://host:port``, ``tls://host:port`` and ``host:port`` (tcp); the host is a
    name, an IPv4 address or an IPv6 address in brackets.

    Raises
    ------
    ConfigError
        Naming the address and what is wrong with it.
    """
    what = f"Dask scheduler address {address!r}"
    if not isinstance(address, str) or not address.strip():
        raise ConfigError(f"{what} is empty: give tcp://host:port")
    protocol, sep, rest = address.partition("://")
    if not sep:
        protocol, rest = "tcp", address
    elif protocol not in ("tcp", "tls"):
        raise ConfigError(f"{what}: the protocol must be tcp:// or tls://, not {protocol}://")
    host, colon, port = rest.rpartition(":")
    if not colon or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(f"{what} needs a port from 1 to 65535 after the host (host:port)")
    if not _HOST.fullmatch(host):
        raise ConfigError(f"{what}: {host!r} is not a host name or IP address")
    return f"{protocol}://{rest}"


class DaskExecutor(Executor):
    """Runs tasks on a Dask distributed cluster, given its scheduler address or a client.

    ``timeout`` bounds the wait for the scheduler to answer (seconds); ``worker_timeout``
    bounds how long a task map waits while the cluster has no worker at all.
    """

    def __init__(
        self,
        address: str | None = None,
        client: Any = None,
        *,
        timeout: float = CONNECT_TIMEOUT,
        worker_timeout: float = WORKER_TIMEOUT,
    ):
        for key, value in (("timeout", timeout), ("worker_timeout", worker_timeout)):
            if not value > 0:
                raise ConfigError(
                    f"executor {key} must be a positive number of seconds, got {value!r}"
                )
        self.worker_timeout = worker_timeout
        try:
            from distributed import Client
        except ImportError as err:  # pragma: no cover - depends on the environment
            raise ConfigError(
                "executor 'dask' needs the 'distributed' package: pip install 'grammar_evo[dask]'"
            ) from err
        self._own = client is None
        if client is not None:
            self.client = client
            return
        if not address:
            raise ConfigError("executor 'dask' needs a scheduler address (tcp://host:8786)")
        full = scheduler_address(address)
        try:
            self.client = Client(full, timeout=timeout)
        except OSError as err:  # distributed's connection timeout is an OSError too
            raise ConfigError(
                f"cannot reach the Dask scheduler at {address!r} within "
                f"{timeout:g} s ([executor] timeout): {err}"
            ) from err

    def _do(self, fn, items):
        from distributed import as_completed

        # workers may join the cluster at any time, so each task tunes its own process
        futures = self.client.map(partial(tuned_call, fn), list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        completed = as_completed(futures, loop=self.client.loop)
        check_every = min(1.0, self.worker_timeout / 4)
        checked = time.monotonic()
        lost_since = None
        while not completed.is_empty():
            batch = completed.next_batch(block=False)
            for future in batch:
                yield index[future.key], future.result()
            now = time.monotonic()
            if batch:
                checked, lost_since = now, None
                continue
            # polling, because as_completed cannot wait with a timeout; results still arrive
            # while this thread sleeps, so only the hand-over is delayed
            time.sleep(0.02)
            if now - checked < check_every:
                continue
            checked = now
            if self._workers():
                lost_since = None
                continue
            lost_since = now if lost_since is None else lost_since
            if now - lost_since >= self.worker_timeout:
                self.client.cancel(futures)
                raise ExecutorError(
                    f"the Dask cluster at {self.client.scheduler.address} has had no worker "
                    f"for {self.worker_timeout:g} s ([executor] worker_timeout); "
                    f"{completed.count()} of {len(futures)} tasks were unfinished"
                )

    def _workers(self) -> int:
        """The number of workers in the cluster now (0 if the scheduler does not answer)."""
        try:
            return len(self.client.nthreads())
        except OSError:
            return 0

    def close(self) -> None:
        if self._own:
            self.client.close()


def make_executor(
    kind: str = "process",
    workers: int | None = None,
    scheduler: str | None = None,
    *,
    timeout: float = CONNECT_TIMEOUT,
    worker_timeout: float = WORKER_TIMEOUT,
) -> Executor:
    """Return an executor by name: ``"serial"``, ``"process"`` or ``"dask"`` (the timeouts, in
    seconds, are the Dask executor's).

    Raises
    ------
    ConfigError
        If the name is unknown, or the Dask scheduler address is malformed or does not answer
        within ``timeout``.
    """
    if kind == "serial":
        return SerialExecutor()
    if kind == "process":
        return ProcessExecutor(workers)
    if kind == "dask":
        return DaskExecutor(scheduler, timeout=timeout, worker_timeout=worker_timeout)
    raise ConfigError(f"executor must be one of 'serial', 'process', 'dask', got {kind!r}")


def chunks(items: Iterable[Any], size: int) -> Iterator[list[Any]]:
    """Yield lists of up to ``size`` consecutive items."""
    batch: list[Any] = []
    for item in items:
        batch.append(item)
        if len(batch) == size:
            yield batch
            batch = []
    if batch:
        yield batch
