"""Process settings for evaluation workers."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from grammar_evo.runtime import keep_freed_memory
from grammar_evo.search.executors import ProcessExecutor

# allocate, touch and free a 32 MB array several times; count the page faults of the last
# rounds, once the heap has reached its high-water mark
PROBE = textwrap.dedent("""
    import resource, sys
    import numpy as np
    from grammar_evo.runtime import keep_freed_memory
    if sys.argv[1] == "tuned":
        assert keep_freed_memory()
    for _ in range(3):
        np.ones(4 << 20).sum()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(5):
        np.ones(4 << 20).sum()
    print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
""")


def faults(mode: str) -> int:
    out = subprocess.run([sys.executable, "-c", PROBE, mode], capture_output=True, text=True,
                         check=True)
    return int(out.stdout.strip())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator only")
def test_freed_memory_is_reused_without_page_faults():
    if not keep_freed_memory():
        pytest.skip("the C library is not glibc")
    # kept in the heap, the pages of a freed array are reused without faulting; by default
    # glibc may map and unmap them (how often depends on its adaptive thresholds, so the
    # benchmark, not this test, shows the difference)
    assert faults("tuned") < 100


def test_setting_is_idempotent():
    assert keep_freed_memory() == keep_freed_memory()


def _tuned(_) -> bool:
    return keep_freed_memory()


def test_process_workers_are_tuned():
    with ProcessExecutor(workers=1) as executor:
        assert executor.map(_tuned, [0]) == [keep_freed_memory()]
