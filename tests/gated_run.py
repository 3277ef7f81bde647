"""Run a config's search whose evaluations after the first N block forever, so that a test
can kill it at a known point (N designs committed, the run unable to finish) instead of racing
the clock. Usage: python tests/gated_run.py CONFIG GATE_DIR N"""

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from grammar_evo.config import load_config
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.search import run_search


@dataclass(frozen=True)
class Gated:
    """An evaluator that lets ``n`` evaluations through, over all worker processes: each takes
    the next numbered ticket file (created exclusively, so each number goes to one
    evaluation), and those past ``n`` never return."""

    inner: object
    gate: str
    n: int

    def evaluate(self, mesh):
        ticket = 1
        while True:
            try:
                os.close(os.open(Path(self.gate) / str(ticket), os.O_CREAT | os.O_EXCL))
                break
            except FileExistsError:
                ticket += 1
        if ticket > self.n:
            time.sleep(3600)
        return self.inner.evaluate(mesh)


def main(config_path: str, gate: str, n: str) -> None:
    config = load_config(config_path)
    toy = get_problem(config.problem.name, **config.problem.params)
    problem = DesignProblem(toy.name, toy.space, Gated(toy.evaluator, gate, int(n)), toy.objectives)
    run_search(config, problem=problem)


if __name__ == "__main__":
    main(*sys.argv[1:])
