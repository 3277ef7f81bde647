"""A design problem as a pymoo ``Problem``: binary genes, minimised metrics, one constraint.

Invalid designs (a genome whose deletion is invalid, or a design the evaluator rejects) get the
constraint value G = 1 (valid designs G = 0) and every objective set to
:data:`INVALID_OBJECTIVE`, a large finite penalty: pymoo ranks feasible designs first, and no
infinity or NaN ever reaches its survival (normalisations, hypervolumes). Without the
constraint (``constrained=False``, for pymoo's MOEA/D, which refuses constraints) the penalty
alone keeps invalid designs behind every valid one.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.problem import Problem

from grammar_evo.design.problem import DesignProblem
from grammar_evo.search.cache import Decoded, Evaluations

INVALID_OBJECTIVE = 1e10


def genomes_of(X) -> list[tuple[bool, ...]]:
    """The rows of a pymoo decision matrix as genomes.

    Raises
    ------
    TypeError
        If the matrix holds values other than 0 and 1 (real-valued operators were used).
    """
    X = np.atleast_2d(np.asarray(X))
    if X.dtype != bool:
        if not np.isin(X, (0, 1)).all():
            raise TypeError(
                f"design genomes are binary, got {X.dtype} values such as "
                f"{X[~np.isin(X, (0, 1))][0]!r}: use binary operators "
                "(grammar_evo.search.operators.make_operators), not pymoo's real-valued "
                "defaults"
            )
        X = X.astype(bool)
    return [tuple(row) for row in X.tolist()]


class DesignSearchProblem(Problem):
    """The pymoo problem of a :class:`~grammar_evo.design.problem.DesignProblem`.

    Every unique design is evaluated once, through ``evaluations`` (a fresh serial
    :class:`~grammar_evo.search.cache.Evaluations` by default), whether the problem is driven
    by the runner or by ``pymoo.optimize.minimize``.

    Parameters
    ----------
    problem : DesignProblem
    evaluations : Evaluations, optional
    constrained : bool
        Whether invalid designs are marked by a constraint (default) or by the penalty alone.
    """

    def __init__(
        self,
        problem: DesignProblem,
        evaluations: Evaluations | None = None,
        constrained: bool = True,
    ):
        self.design_problem = problem
        self.evaluations = evaluations or Evaluations(problem)
        self.constrained = constrained
        super().__init__(
            n_var=problem.space.n_genes,
            n_obj=len(problem.objectives),
            n_ieq_constr=1 if constrained else 0,
            xl=0,
            xu=1,
            vtype=bool,
            requires_kwargs=True,
        )

    def _evaluate(self, X, out, *args, algorithm=None, **kwargs):
        # the generation a design is first seen in is part of the run's record
        generation = getattr(algorithm, "n_gen", None) or 0
        outcomes = self.evaluations.evaluate(genomes_of(X), generation)
        names = self.design_problem.objectives
        F = np.full((len(outcomes), self.n_obj), INVALID_OBJECTIVE)
        G = np.ones((len(outcomes), 1))
        for i, outcome in enumerate(outcomes):
            if not isinstance(outcome, Decoded) and outcome.valid:
                F[i] = outcome.objectives(names)
                G[i] = 0.0
        out["F"] = F
        if self.constrained:
            out["G"] = G
