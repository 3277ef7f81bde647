"""A design problem: a design space, an evaluator and the names of its objectives."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from grammar_evo.design.space import DesignSpace, with_anchors
from grammar_evo.mesh.quadmesh import QuadMesh


class EvaluationLike(Protocol):
    """What an evaluator returns: metrics by name, validity with a reason, stage timings."""

    metrics: dict[str, float]
    valid: bool
    reason: str | None


class EvaluatorLike(Protocol):
    def evaluate(self, mesh: QuadMesh) -> EvaluationLike: ...


@dataclass(frozen=True)
class DesignProblem:
    """A problem to search: every objective is minimised.

    Attributes
    ----------
    name : str
    space : DesignSpace
    evaluator : object with ``evaluate(mesh)``
    objectives : tuple of str
        Metric names, in objective order.
    info : dict
        Free description (how the supermesh was built, symmetry, references).

    Examples
    --------
    >>> problem = ge.get_problem("toy")
    >>> problem.name, problem.objectives, problem.space.n_genes
    ('toy', ('faces', 'singular', 'inv_length'), 10)
    """

    name: str
    space: DesignSpace
    evaluator: Any
    objectives: tuple[str, ...]
    info: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        # designs are told apart as the evaluator sees them (see design.space: design keys)
        object.__setattr__(self, "space", with_anchors(self.space, self.evaluator))
