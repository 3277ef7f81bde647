"""Process settings of evaluation processes, and worker processes that end with their parent.

Each check runs in a fresh interpreter, so that what it sees was set by the code under test and
not inherited from the test process (process-pool workers are forked from their parent).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

linux_only = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="reads /proc and glibc's heap"
)

# a 32 MB array is above glibc's largest default mmap threshold (32 MB on 64-bit systems), so
# by default it gets a memory map of its own and leaves the heap as it was; kept in the heap,
# it leaves the heap about that much larger after it is freed
PROBES = textwrap.dedent("""
    import ctypes, json, os, threading

    def heap_size():
        size = 0
        with open("/proc/self/maps") as maps:
            # the heap may be listed as several consecutive mappings
            for line in maps:
                if line.rstrip().endswith("[heap]"):
                    lo, hi = line.split()[0].split("-")
                    size += int(hi, 16) - int(lo, 16)
        return size

    def heap_after_free():
        import numpy as np
        before = heap_size()
        a = np.ones(4 << 20)
        del a
        return heap_size() - before

    def blas_threads():
        import numpy, scipy.linalg
        from threadpoolctl import threadpool_info
        return max(d["num_threads"] for d in threadpool_info())

    def pdeathsig():
        value = ctypes.c_int(0)
        ctypes.CDLL(None).prctl(2, ctypes.byref(value), 0, 0, 0)  # PR_GET_PDEATHSIG
        return value.value

    def state(_=None):
        return {"heap_growth": heap_after_free(), "blas_threads": blas_threads(),
                "pdeathsig": pdeathsig(),
                "threads": sorted(t.name for t in threading.enumerate())}
""")
# half the array: what free space the heap had before can take a little off its growth
HEAP_MIN = 16 << 20


# thread counts a parent process may have set for its children (Dask's nanny sets them in
# os.environ, so a test run that started a cluster before this one would pass them on)
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def probe(script: str) -> dict:
    """The JSON that ``script`` (run after :data:`PROBES` in a fresh interpreter, without
    inherited BLAS thread settings) prints."""
    env = {k: v for k, v in os.environ.items() if k not in _THREAD_VARIABLES}
    out = subprocess.run(
        [sys.executable, "-c", PROBES + textwrap.dedent(script)],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
        env=env,
    )
    return json.loads(out.stdout)


@pytest.mark.slow
@linux_only
def test_freed_memory_stays_in_the_heap():
    default = probe("print(json.dumps(state()))")
    tuned = probe("""
        from grammar_evo.runtime import keep_freed_memory
        assert keep_freed_memory() and keep_freed_memory()
        print(json.dumps(state()))
    """)
    assert default["heap_growth"] < HEAP_MIN  # the probe can tell the settings apart
    assert tuned["heap_growth"] >= HEAP_MIN


@pytest.mark.slow
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: one BLAS thread anyway")
def test_blas_is_held_to_one_thread_only_when_asked():
    plain = probe("""
        import grammar_evo.search.executors
        print(json.dumps(state()))
    """)
    limited = probe("""
        from grammar_evo.runtime import single_blas_thread
        single_blas_thread()
        print(json.dumps(state()))
    """)
    # importing the library changes nothing; the call limits numpy's and scipy's BLAS alike
    assert plain["blas_threads"] > 1
    assert limited["blas_threads"] == 1


@pytest.mark.slow
@linux_only
def test_tuned_call_tunes_the_process_it_runs_in():
    out = probe("""
        from grammar_evo.runtime import tuned_call
        print(json.dumps(tuned_call(state, None)))
    """)
    assert out["heap_growth"] >= HEAP_MIN and out["blas_threads"] == 1


@pytest.mark.slow
@linux_only
def test_process_workers_are_tuned_and_watch_their_parent():
    out = probe("""
        from grammar_evo.search.executors import ProcessExecutor
        with ProcessExecutor(workers=1) as executor:
            worker = executor.map(state, [0])[0]
        print(json.dumps({"parent": state(), "worker": worker}))
    """)
    parent, worker = out["parent"], out["worker"]
    # the parent is untuned, so the worker's settings are its own initializer's
    assert parent["heap_growth"] < HEAP_MIN and parent["pdeathsig"] == 0
    assert worker["heap_growth"] >= HEAP_MIN
    assert worker["pdeathsig"] == signal.SIGKILL
    assert "end-with-parent" in worker["threads"]
    if (os.cpu_count() or 1) > 1:
        assert parent["blas_threads"] > 1 and worker["blas_threads"] == 1


def _children(pid: int) -> set[int]:
    """Live processes whose parent is ``pid``, from /proc."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            # the command name, in parentheses, may hold spaces: the fields follow the last ')'
            fields = stat.read_text().rpartition(")")[2].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.add(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    except OSError:
        return False
    return fields[0] != "Z"  # a zombie has ended; only its exit status is left


def _wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def _end(pids) -> None:
    for pid in pids:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)


TOY_RUN = """
name = "orphans"
[problem]
name = "toy"
params = { teeth = 8, delay = 5.0 }
[algorithm]
pop_size = 8
[termination]
generations = 100
[executor]
kind = "process"
workers = 2
"""


@pytest.mark.slow
@linux_only
def test_killing_a_run_ends_its_workers(tmp_path):
    config = tmp_path / "orphans.toml"
    config.write_text(TOY_RUN)
    run = subprocess.Popen(
        [sys.executable, "-m", "grammar_evo.cli", "run", str(config), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    workers: set[int] = set()
    try:
        # every evaluation sleeps 5 s, so the workers are busy when the run is killed
        started = _wait_for(
            lambda: len(workers.update(_children(run.pid)) or workers) >= 2, timeout=60
        )
        assert started, f"no workers started: {run.stderr.read1().decode() if run.poll() else ''}"
        run.send_signal(signal.SIGKILL)
        run.wait(timeout=10)
        survivors = lambda: {pid for pid in workers if _alive(pid)}  # noqa: E731
        assert _wait_for(lambda: not survivors(), timeout=5), f"workers {survivors()} survive"
    finally:
        run.kill()
        _end(workers)
        run.stderr.close()


WATCHED_CHILD = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", '''
import os, sys, time
from grammar_evo.runtime import end_with_parent
end_with_parent(kernel_signal=False)
print(os.getpid(), flush=True)
time.sleep(60)
'''], stdout=sys.stdout)
time.sleep(60)
"""


@pytest.mark.slow
@linux_only
def test_the_watchdog_alone_ends_an_orphan():
    # without the kernel's signal (as off Linux), the watchdog thread must end the child
    middle = subprocess.Popen(
        [sys.executable, "-c", WATCHED_CHILD], stdout=subprocess.PIPE, text=True
    )
    child = None
    try:
        child = int(middle.stdout.readline())
        assert _alive(child)
        middle.send_signal(signal.SIGKILL)
        middle.wait(timeout=10)
        assert _wait_for(lambda: not _alive(child), timeout=3), "the orphan is still alive"
    finally:
        middle.kill()
        _end([child] if child else [])
        middle.stdout.close()
