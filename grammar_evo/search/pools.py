"""The bookkeeping both screening searches share: features of a population's decoded designs,
taking the chosen candidates out of a pool, and the front of what has been evaluated."""

from __future__ import annotations

import numpy as np
from pymoo.core.population import Population
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from grammar_evo.evaluators.descriptors import FEATURE_NAMES
from grammar_evo.search.problem import genomes_of


def design_features(evaluations, pop: Population) -> tuple[np.ndarray, np.ndarray]:
    """The genome bits and the decoded designs' descriptor counts of ``pop``.

    Returns
    -------
    tuple of ndarray
        Bits, shape (n, genes), and counts, shape (n, len(FEATURE_NAMES)); a design that does
        not decode has zero counts.
    """
    genomes = genomes_of(pop.get("X"))
    counts = [evaluations.decode(g).features for g in genomes]
    width = len(FEATURE_NAMES)
    rows = [c if len(c) == width else (0,) * width for c in counts]
    return np.array(genomes, dtype=bool).reshape(len(pop), -1), np.array(rows, dtype=float)


def model_target(F: np.ndarray) -> np.ndarray:
    """The objectives a surrogate fits: their logs when all are positive, else as they are.

    Dominance is unchanged by a monotone map per objective, and logs of positive metrics fit
    better.
    """
    return np.log(F) if np.all(F > 0) else F


def take(candidates: Population, chosen: np.ndarray) -> tuple[Population, Population]:
    """The chosen candidates as a new population to evaluate, and the pool without them."""
    keep = np.ones(len(candidates), dtype=bool)
    keep[chosen] = False
    return Population.new(X=candidates[chosen].get("X")), candidates[keep]


def evaluated_front(found: Population) -> Population:
    """The non-dominated feasible designs of ``found``, or all of it when none is feasible."""
    feasible = found[found.get("feas")]
    if not len(feasible):
        return found
    return feasible[NonDominatedSorting().do(feasible.get("F"), only_non_dominated_front=True)]


def most_promising(candidates: Population, score: np.ndarray, limit: int) -> Population:
    """The ``limit`` candidates of highest ``score`` (ties: the earlier), in pool order."""
    if len(candidates) <= limit:
        return candidates
    best = np.sort(np.argsort(-np.asarray(score, dtype=float), kind="stable")[:limit])
    return candidates[best]
