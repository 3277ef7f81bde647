"""The similarity algebra of Oval et al. (sections 2.2-2.3): distance, intersection, union,
intermediary meshes and the family of hybrids."""

from grammar_evo.algebra.distance import DistanceResult, Submesh, SubmeshDeletion, distance
from grammar_evo.algebra.hybrids import Hybrids, hybrids
from grammar_evo.algebra.intermediary import Intermediary, intermediary
from grammar_evo.algebra.intersection import intersection
from grammar_evo.algebra.union import COMMON, Supermesh, UnionResult, union

__all__ = [
    "COMMON",
    "DistanceResult",
    "Hybrids",
    "Intermediary",
    "Submesh",
    "SubmeshDeletion",
    "Supermesh",
    "UnionResult",
    "distance",
    "hybrids",
    "intermediary",
    "intersection",
    "union",
]
