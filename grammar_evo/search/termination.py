"""Terminations by generations, unique evaluations and wall time (the first reached stops)."""

from __future__ import annotations

from pymoo.core.termination import TerminateIfAny, Termination
from pymoo.termination.max_gen import MaximumGenerationTermination
from pymoo.termination.max_time import TimeBasedTermination

from grammar_evo.config import TerminationConfig


class UniqueEvaluations(Termination):
    """Stops once the run has evaluated ``limit`` unique designs (checked after each
    generation, so the last generation may go past it)."""

    def __init__(self, limit: int):
        super().__init__()
        self.limit = limit

    def _update(self, algorithm) -> float:
        return algorithm.problem.evaluations.n_unique / self.limit


def make_termination(config: TerminationConfig, *extra: Termination) -> TerminateIfAny:
    """The termination of ``config``, plus any ``extra`` criteria."""
    criteria: list[Termination] = []
    if config.generations is not None:
        criteria.append(MaximumGenerationTermination(config.generations))
    if config.unique_evaluations is not None:
        criteria.append(UniqueEvaluations(config.unique_evaluations))
    if config.wall_time is not None:
        criteria.append(TimeBasedTermination(config.wall_time))
    return TerminateIfAny(*criteria, *extra)


def describe_stop(termination: TerminateIfAny) -> str:
    """Which criteria of ``termination`` have been reached, in words."""
    reached = []
    for t in termination.criteria:
        if t.perc < 1.0:
            continue
        if isinstance(t, MaximumGenerationTermination):
            reached.append(f"{t.n_max_gen} generations reached")
        elif isinstance(t, UniqueEvaluations):
            reached.append(f"{t.limit} unique evaluations reached")
        elif isinstance(t, TimeBasedTermination):
            reached.append(f"wall time of {t.max_time:g} s reached")
        else:
            reached.append(f"{type(t).__name__} reached")
    return "; ".join(reached) or "terminated"
