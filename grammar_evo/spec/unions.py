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
            raise IndexError(
                f"supermesh_index {index} is out of range: the union has {n} supermeshes"
            )
        return Choice(index, n, f"supermesh_index = {index}")
    if n == 0:
        raise IndexError("the union has no supermesh")
    strips = [sm.mesh.n_strips for sm in result.supermeshes]
    if rule == "first":
        return Choice(0, n, rule)
    best = max(strips) if rule == "most_strips" else min(strips)
    return Choice(strips.index(best), n, rule)


def isomorphic_pairs(meshes: Sequence[QuadMesh]) -> list[str]:
    """A sentence for each pair of isomorphic inputs (their union adds nothing)."""
    keys = [canonical_key(m) for m in meshes]
    return [
        f"inputs {i} and {j} are isomorphic: their union is the input itself"
        for i in range(len(meshes))
        for j in range(i + 1, len(meshes))
        if keys[i] == keys[j]
    ]


def why_no_union(meshes: Sequence[QuadMesh], result: UnionResult) -> list[str]:
    """Plain reasons why ``result`` (the union of ``meshes``) holds no supermesh.

    Examples
    --------
    >>> why_no_union([ge.grid(2, 2), ge.grid(2, 2)], union([ge.grid(2, 2), ge.grid(2, 2)]))[0]
    'inputs 0 and 1 are isomorphic: their union is the input itself'
    """
    reasons = isomorphic_pairs(meshes)
    if reasons:
        return reasons
    if not result.submeshes:
        return [
            "the inputs have no common submesh: no strip deletions of each lead to "
            "isomorphic meshes"
        ]
    for k, sub in enumerate(result.submeshes):
        base = sub.records[0][0]
        items = [(0, t, pe) for t, pe in sorted(base.polyedges.items())]
        for i, records in enumerate(sub.records[1:], start=1):
            phi = next(iter(isomorphisms(records[0].mesh, base.mesh)), None)
            if phi is not None:
                items += [
                    (i, t, tuple(phi[v] for v in pe))
                    for t, pe in sorted(records[0].polyedges.items())
                ]
        try:
            # as the paper adds them: every input's polyedges, the longest first
            added = add_strips(base.mesh, [pe for _, _, pe in items])
        except PolyedgeError as err:
            reasons.append(f"submesh {k}: a polyedge is not a path of the submesh ({err})")
            continue
        for index, why in sorted(added.skipped.items()):
            i, t, _ = items[index]
            reasons.append(
                f"submesh {k}: strip {t} of input {i} cannot be added back after the others: {why}"
            )
    if not reasons:
        reasons.append(
            f"{result.n_failed} of {result.n_combinations} combinations of the "
            "inputs' strips gave no mesh containing every input: adding one "
            "input's strips breaks another's (no order of addition keeps them all)"
        )
    return reasons


def unite(meshes: Sequence[QuadMesh]) -> UnionResult:
    """The union of ``meshes`` (see :func:`grammar_evo.algebra.union.union`)."""
    return union(list(meshes))
