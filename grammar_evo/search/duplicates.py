"""Duplicate elimination by design key, not by genome.

Two genomes are duplicates when they decode to the same design (equal keys). An invalid genome
has no design; invalid genomes of the same reason are duplicates of each other (to the search
they are one non-design: same penalty, same constraint). Optionally (the default) an offspring
is also rejected when this run has evaluated its design (or met its invalid reason) already:
the search then only ever proposes unseen designs.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.duplicate import DuplicateElimination

from grammar_evo.search.cache import Evaluations
from grammar_evo.search.problem import genomes_of


class KeyDuplicateElimination(DuplicateElimination):
    """pymoo duplicate elimination comparing design keys (memoised per genome).

    Parameters
    ----------
    evaluations : Evaluations
        The run's decoding memo and history.
    reject_evaluated : bool
        Also reject designs the run has evaluated.
    """

    def __init__(self, evaluations: Evaluations, reject_evaluated: bool = True):
        super().__init__()
        self.evaluations = evaluations
        self.reject_evaluated = reject_evaluated

    def _identities(self, pop) -> list:
        return [self.evaluations.identity(g) for g in genomes_of(pop.get("X"))]

    def _do(self, pop, other, is_duplicate: np.ndarray) -> np.ndarray:
        ids = self._identities(pop)
        if other is None:
            # within ``pop``: the first of equal designs is kept, as pymoo does
            first: set = set()
            for i, identity in enumerate(ids):
                if identity in first or (self.reject_evaluated and self.evaluations.seen(identity)):
                    is_duplicate[i] = True
                first.add(identity)
        else:
            known = set(self._identities(other))
            for i, identity in enumerate(ids):
                if identity in known:
                    is_duplicate[i] = True
        return is_duplicate
