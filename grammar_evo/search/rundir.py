"""Run directories: where a run may write (:func:`check_output`) and one process per run
directory at a time (:class:`RunLock`).

The lock is an ``fcntl.flock`` on ``run.lock`` inside the run directory, which holds the pid
and host of its holder. The kernel releases a flock when its process dies, however it dies, so
a lock file left by a killed run is simply taken over by the next one; a live holder is named
in the error. Forked worker processes drop their inherited copy of the lock at once, so that
a killed driver's lock is free even while its workers linger.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
from pathlib import Path

from grammar_evo.errors import ConfigError

LOCK_NAME = "run.lock"
# the lock fds this process holds; a forked child (a worker) closes its copies at once, or the
# lock would outlive a killed run for as long as its workers do
_HELD: set[int] = set()


def _close_held_in_child() -> None:
    for fd in _HELD:
        os.close(fd)
    _HELD.clear()


os.register_at_fork(after_in_child=_close_held_in_child)


def check_output(run_dir: Path, config_file: Path | None = None) -> Path:
    """Create the run directory ``run_dir`` if needed and return it, resolved.

    A run directory must be a folder of its own: not the folder holding the config file nor
    any folder above it (``output = ""`` or ``"."`` would mix the run's store and report with
    the configs), not a file, and writable.

    Raises
    ------
    ConfigError
        Naming the ``[output]`` key and the path, if the directory is not allowed, is (or is
        under) a file, or cannot be created or written.
    """
    path = Path(run_dir).expanduser().resolve()
    where = f"[output] {path}"
    if config_file is not None:
        folder = Path(config_file).resolve().parent
        if folder == path or path in folder.parents:
            raise ConfigError(
                f"{where} holds the config file {config_file}: a run directory "
                'must be a folder of its own, e.g. output = "out/<name>"'
            )
    for p in (path, *path.parents):
        if p.exists() and not p.is_dir():
            raise ConfigError(f"{where} cannot be a run directory: {p} is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{where} cannot be created: {err.strerror or err}") from err
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"{where} is not writable")
    return path


class RunLock:
    """The exclusive lock of a run directory, held from :meth:`acquire` to :meth:`release`
    (or as a context manager).

    Raises
    ------
    ConfigError
        On acquiring, if another process (or another open lock of this one) holds it: the
        message names the holder's pid and host; or if ``run.lock`` cannot be written, or
        holds something else than a lock of a run.
    """

    def __init__(self, run_dir: str | Path):
        self.path = Path(run_dir) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise ConfigError(
                f"cannot lock the run directory: {self.path}: {err.strerror or err}"
            ) from err
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_holder(fd)
            os.close(fd)
            raise ConfigError(
                f"{self.path.parent} is in use by process {holder.get('pid', '?')} on host "
                f"{holder.get('host', '?')} (lock {self.path}): wait for that run to end, or "
                "choose another output directory"
            ) from None
        try:
            if os.fstat(fd).st_size and not _read_holder(fd):
                raise ConfigError(
                    f"{self.path} is not a grammar_evo lock file: move it away "
                    "or choose another output directory"
                )
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(holder_info()).encode(), 0)
        except BaseException:
            os.close(fd)  # closing releases the flock
            raise
        self._fd = fd
        _HELD.add(fd)
        return self

    def release(self) -> None:
        """Release the lock (the file stays: removing it could race with a new holder)."""
        if self._fd is not None:
            _HELD.discard(self._fd)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def holder_info() -> dict:
    """What a lock file says about its holder: this process's pid and host."""
    return {"pid": os.getpid(), "host": socket.gethostname()}


def _read_holder(fd: int) -> dict:
    try:
        data = json.loads(os.pread(fd, 4096, 0) or b"{}")
    except (ValueError, OSError):
        return {}
    return data if isinstance(data, dict) and "pid" in data else {}


def lock_holder(run_dir: str | Path) -> dict | None:
    """The holder (``pid``, ``host``) of a run directory's lock, or None if no live process
    holds it (no lock file, or one left by a process that died)."""
    path = Path(run_dir) / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _read_holder(fd) or {}
    finally:
        os.close(fd)
    return None
