"""Executors: where tasks run (in process, on local processes, on a Dask cluster).

Every executor maps a picklable callable over items and yields ``(index, result)`` pairs as
tasks complete, so the caller can store each result as soon as it exists. Results are pure
functions of their items, so the executor never changes them: only the order of completion
differs, and callers sort by index where order matters.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from functools import partial
from typing import Any

from grammar_evo.errors import ConfigError
from grammar_evo.runtime import keep_freed_memory, tuned_call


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
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             initializer=keep_freed_memory)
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


class DaskExecutor(Executor):
    """Runs tasks on a Dask distributed cluster, given its scheduler address or a client."""

    def __init__(self, address: str | None = None, client: Any = None):
        try:
            from distributed import Client
        except ImportError as err:  # pragma: no cover - depends on the environment
            raise ConfigError(
                "executor 'dask' needs the 'distributed' package: pip install 'grammar_evo[dask]'"
            ) from err
        if client is None and not address:
            raise ConfigError("executor 'dask' needs a scheduler address (tcp://host:8786)")
        self._own = client is None
        self.client = client if client is not None else Client(address)

    def _do(self, fn, items):
        from distributed import as_completed

        # workers may join the cluster at any time, so each task tunes its own process
        futures = self.client.map(partial(tuned_call, fn), list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            yield index[future.key], future.result()

    def close(self) -> None:
        if self._own:
            self.client.close()


def make_executor(kind: str = "process", workers: int | None = None,
                  scheduler: str | None = None) -> Executor:
    """Return an executor by name: ``"serial"``, ``"process"`` or ``"dask"``.

    Raises
    ------
    ConfigError
        If the name is unknown.
    """
    if kind == "serial":
        return SerialExecutor()
    if kind == "process":
        return ProcessExecutor(workers)
    if kind == "dask":
        return DaskExecutor(scheduler)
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
