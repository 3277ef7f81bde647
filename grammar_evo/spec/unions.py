"""The union of a problem's inputs, the rule that picks one supermesh, and why there is none."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from grammar_evo.algebra.union import UnionResult, union
from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.tracking import add_strips
from grammar_evo.mesh.isomorphism import canonical_key, isomorphisms
from grammar_evo.mesh.quadmesh import QuadMesh


@dataclass(frozen=True)
class Choice:
    """Which supermesh of a union a problem uses: its index, how many there were, the rule."""

    index: int
    n_supermeshes: int
    rule: str


def choose(result: UnionResult, rule: str, index: int | None) -> Choice:
    """Pick a supermesh: by ``index`` when given, else by ``rule`` (``most_strips``,
    ``fewest_strips``: ties go to the first found; ``first``).

    Raises
    ------
    IndexError
        If ``index`` is past the supermeshes, or there is none.
    """
    n = len(result.supermeshes)
    if index is not None:
        if not 0 <= index < n:
            raise IndexError(f"supermesh_index {index} is out of range: the union has {n} "
                             "supermeshes")
        return Choice(index, n, f"supermesh_index = {index}")
    if n == 0:
        raise IndexError("the union has no supermesh")
    strips = [sm.mesh.n_strips for sm in result.supermeshes]
    if rule == "first":
        return Choice(0, n, rule)
    best = max(strips) if rule == "most_strips" else min(strips)
    return Choice(strips.index(best), n, rule)


def why_no_union(meshes: Sequence[QuadMesh], result: UnionResult) -> list[str]:
    """Plain reasons why ``result`` (the union of ``meshes``) holds no supermesh.

    Examples
    --------
    >>> why_no_union([ge.grid(2, 2), ge.grid(2, 2)], union([ge.grid(2, 2), ge.grid(2, 2)]))[0]
    'inputs 0 and 1 are isomorphic: their union is the input itself'
    """
    reasons = []
    keys = [canonical_key(m) for m in meshes]
    for i in range(len(meshes)):
        for j in range(i + 1, len(meshes)):
            if keys[i] == keys[j]:
                reasons.append(f"inputs {i} and {j} are isomorphic: their union is the input "
                               "itself")
    if reasons:
        return reasons
    if not result.submeshes:
        return ["the inputs have no common submesh: no strip deletions of each lead to "
                "isomorphic meshes"]
    for k, sub in enumerate(result.submeshes):
        for i, records in enumerate(sub.records):
            for rec in records[:1]:
                base = sub.records[0][0]
                phi = next(iter(isomorphisms(rec.mesh, base.mesh)), None)
                if phi is None:
                    continue
                for s, pe in sorted(rec.polyedges.items()):
                    mapped = tuple(phi[v] for v in pe)
                    try:
                        added = add_strips(base.mesh, [mapped], longest_first=False)
                    except PolyedgeError as err:
                        reasons.append(f"submesh {k}: strip {s} of input {i} cannot be added "
                                       f"back ({err})")
                        continue
                    if added.skipped:
                        why = next(iter(added.skipped.values()))
                        reasons.append(f"submesh {k}: strip {s} of input {i} cannot be added "
                                       f"back: its polyedge {why}")
    if not reasons:
        reasons.append(f"{result.n_failed} of {result.n_combinations} combinations of the "
                       "inputs' strips gave no mesh containing every input: adding one "
                       "input's strips breaks another's (no order of addition keeps them all)")
    return reasons


def unite(meshes: Sequence[QuadMesh]) -> UnionResult:
    """The union of ``meshes`` (see :func:`grammar_evo.algebra.union.union`)."""
    return union(list(meshes))
