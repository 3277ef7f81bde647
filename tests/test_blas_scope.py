"""Evaluations hold BLAS to one thread for their own duration only (no process-wide change)."""

import subprocess
import sys
import textwrap

import pytest

PROBE = textwrap.dedent("""
    import json
    from threadpoolctl import threadpool_info
    from grammar_evo.evaluators.core import Evaluator
    from grammar_evo.mesh.primitives import grid

    def blas_threads():
        return max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")

    class Probe(Evaluator):
        metric_names = ("threads",)

        def _do(self, mesh, stages):
            return {"threads": float(blas_threads())}

    before = blas_threads()
    inside = Probe(None).evaluate(grid(2, 2)).metrics["threads"]
    print(json.dumps([before, inside, blas_threads()]))
""")


@pytest.mark.slow
def test_an_evaluation_runs_blas_on_one_thread_and_restores_the_process():
    import json

    # two BLAS threads by default where the machine has two cores or more: force it
    env = {"OPENBLAS_NUM_THREADS": "2", "PATH": "/usr/bin:/bin"}
    out = subprocess.run(
        [sys.executable, "-c", PROBE], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.returncode == 0, out.stderr
    before, inside, after = json.loads(out.stdout.strip().splitlines()[-1])
    if before < 2:
        pytest.skip(f"BLAS starts with {before} thread here: nothing to limit")
    assert inside == 1
    assert after == before
