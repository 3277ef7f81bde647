"""Union supermeshes of N quad meshes (Oval et al., sections 2.3.2-2.3.3, Figs. 13-14).

For each common submesh, one record (clean deletion) of the first input gives the *base*
copy of the submesh, with that input's polyedges in its vertex indices. For every other input,
each of its records and each vertex bijection from its copy onto the base (the copies are
isomorphic, and symmetric submeshes have several bijections) maps its polyedges onto the base.
All the polyedges are then added with :func:`grammar_evo.grammar.tracking.add_strips`, the remaining
ones updated after each addition. The non-isomorphic results are the supermeshes.

The paper adds the longest polyedge first. Updating a polyedge over an addition is ambiguous
(which copy of a split vertex it follows), so that order can give a mesh that does not contain
every input. Each result is therefore checked: deleting the strips of the other inputs must
give, cleanly, a mesh isomorphic to each input. Up to ``max_orders`` orders are tried (longest
first, then the other permutations) and every order that passes gives a supermesh: the
paper's order is one of them, and the others recover supermeshes it misses (Fig. 11: three
instead of one). Bijections that map the polyedges of a record onto the same set (compared in
canonical polyedge form), and orders that only swap equal polyedges, are tried once. A
combination with no passing order (a polyedge that cannot be added, e.g. one that runs back
along an edge, or no order giving every input) is counted in ``UnionResult.n_failed``.

Each supermesh records the provenance of its strips: the input a strip was added from, or
common (a strip of the submesh, found again through the face it crosses: old faces keep their
indices through additions).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import permutations, product

from grammar_evo.algebra._search import is_clean
from grammar_evo.algebra.distance import Submesh, SubmeshDeletion
from grammar_evo.algebra.intersection import intersection
from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.tracking import add_strips
from grammar_evo.mesh.isomorphism import canonical_key, isomorphisms
from grammar_evo.mesh.polyedges import Polyedge, canonical_polyedge, parse_polyedge
from grammar_evo.mesh.quadmesh import QuadMesh

COMMON = None

# (input, strip of that input, polyedge in the base copy's vertex indices)
Item = tuple[int, int, Polyedge]


@dataclass(frozen=True)
class Supermesh:
    """A union supermesh.

    Attributes
    ----------
    mesh : QuadMesh
    submesh : Submesh
        The submesh it was built on.
    records : tuple of SubmeshDeletion
        For each input, the record (way of reaching the submesh) whose polyedges were added;
        the strips were added to the copy of ``records[0]``.
    additions : tuple of (int, int, tuple)
        The polyedges added: (input, strip of that input, polyedge in the base copy).
    provenance : tuple of (int or None)
        For each strip of ``mesh``: the input it was added from, None for a common strip.
    sources : tuple of ((int, int) or None)
        For each strip of ``mesh``: (input, strip of that input) for an added strip, None for
        a common one.
    """

    mesh: QuadMesh
    submesh: Submesh
    records: tuple[SubmeshDeletion, ...]
    additions: tuple[Item, ...]
    provenance: tuple[int | None, ...]
    sources: tuple[tuple[int, int] | None, ...]

    @property
    def dissimilar(self) -> tuple[int, ...]:
        """The strips added from some input (not common)."""
        return tuple(s for s, p in enumerate(self.provenance) if p is not COMMON)

    def strips_of(self, i: int) -> tuple[int, ...]:
        """The strips input ``i`` has in common with the supermesh: common ones and its own."""
        return tuple(s for s, p in enumerate(self.provenance) if p is COMMON or p == i)


@dataclass(frozen=True)
class UnionResult:
    """The result of :func:`union`.

    Attributes
    ----------
    supermeshes : tuple of Supermesh
        The non-isomorphic supermeshes (the first combination found for each).
    submeshes : tuple of Submesh
        The common submeshes they were built on (:func:`intersection`).
    n_combinations : int
        Distinct combinations of records and bijections whose strips were added.
    n_failed : int
        Of those, the ones where a strip could not be added or traced.
    """

    supermeshes: tuple[Supermesh, ...]
    submeshes: tuple[Submesh, ...]
    n_combinations: int
    n_failed: int


def _mapped_options(
    i: int, records: Sequence[SubmeshDeletion], target: QuadMesh
) -> list[tuple[SubmeshDeletion, tuple[Item, ...]]]:
    """Every distinct set of input i's polyedges mapped onto ``target`` by a bijection, with
    the record it comes from."""
    options: dict[tuple, tuple[SubmeshDeletion, tuple[Item, ...]]] = {}
    for rec in records:
        items = sorted(rec.polyedges.items())
        for phi in isomorphisms(rec.mesh, target):
            mapped = tuple((i, s, tuple(phi[v] for v in pe)) for s, pe in items)
            signature = tuple(sorted(canonical_polyedge(pe) for _, _, pe in mapped))
            options.setdefault(signature, (rec, mapped))
    return list(options.values())


def _build(
    sub: Submesh, records: tuple[SubmeshDeletion, ...], items: tuple[Item, ...]
) -> Supermesh | None:
    """Add the polyedges to the base copy in the given order; None when one could not be
    added or the strips could not be traced."""
    base = records[0]
    try:
        added = add_strips(base.mesh, [pe for _, _, pe in items], longest_first=False)
    except PolyedgeError:
        return None
    if added.skipped:
        return None
    mesh = added.mesh
    face_strips = mesh.strips.face_strips
    unset = object()
    provenance: list = [unset] * mesh.n_strips
    sources: list = [None] * mesh.n_strips
    for strip in base.mesh.strips:
        s = face_strips[strip.faces[0]][strip.directions[0]]
        if provenance[s] is not unset:
            return None
        provenance[s] = COMMON
    for (i, t, _), s in zip(items, added.strips, strict=True):
        if provenance[s] is not unset:
            return None
        provenance[s], sources[s] = i, (i, t)
    if any(p is unset for p in provenance):
        return None
    return Supermesh(mesh, sub, records, items, tuple(provenance), tuple(sources))


def contains_inputs(sm: Supermesh, input_keys: Sequence[bytes]) -> bool:
    """Return True when deleting the strips of the other inputs from ``sm`` gives, for every
    input, a clean deletion isomorphic to that input (keys from :func:`canonical_key`)."""
    for i, key in enumerate(input_keys):
        others = [s for s, p in enumerate(sm.provenance) if p is not COMMON and p != i]
        d = delete_strips(sm.mesh, others)
        if not is_clean(sm.mesh, d) or canonical_key(d.mesh) != key:
            return False
    return True


def _orders(items: tuple[Item, ...], max_orders: int):
    """Yield up to ``max_orders`` orders of addition: longest polyedge first (the paper's
    order), then the other permutations, skipping those that only swap equal polyedges of
    the same input (they add the same strips)."""
    ranked = sorted(items, key=lambda it: -len(parse_polyedge(it[2]).path))
    seen = set()
    for order in permutations(ranked):
        signature = tuple((i, canonical_polyedge(pe)) for i, _, pe in order)
        if signature not in seen:
            seen.add(signature)
            yield order
            if len(seen) == max_orders:
                return


def supermeshes_of(
    sub: Submesh, input_keys: Sequence[bytes], max_orders: int = 24
) -> tuple[dict[bytes, Supermesh], int, int]:
    """Return the supermeshes of one submesh by canonical key, the number of combinations
    tried and the number that gave no supermesh containing every input."""
    found: dict[bytes, Supermesh] = {}
    tried = failed = 0
    for base in sub.records[0]:
        own = tuple((0, s, pe) for s, pe in sorted(base.polyedges.items()))
        options = [
            _mapped_options(i, recs, base.mesh) for i, recs in enumerate(sub.records) if i > 0
        ]
        seen = set()
        for combo in product(*options):
            records = (base, *(rec for rec, _ in combo))
            items = own + tuple(it for _, mapped in combo for it in mapped)
            signature = tuple(sorted((i, canonical_polyedge(pe)) for i, _, pe in items))
            if signature in seen:
                continue
            seen.add(signature)
            tried += 1
            ok = False
            for order in _orders(items, max_orders):
                sm = _build(sub, records, order)
                if sm is not None and contains_inputs(sm, input_keys):
                    found.setdefault(canonical_key(sm.mesh), sm)
                    ok = True
            failed += not ok
    return found, tried, failed


def union(meshes: Sequence[QuadMesh], fast: bool = True, max_orders: int = 24) -> UnionResult:
    """Return the union supermeshes of ``meshes``.

    Parameters
    ----------
    meshes : sequence of QuadMesh
        At least one mesh, all with the same number of boundaries.
    fast : bool
        Passed to :func:`intersection`.
    max_orders : int
        Orders of addition tried per combination (longest polyedge first, then the other
        permutations) until one gives a supermesh containing every input.

    Returns
    -------
    UnionResult
        No supermesh when the inputs share no submesh.

    Raises
    ------
    ValueError
        If ``meshes`` is empty or the meshes have different numbers of boundaries.
    TypeError
        If an input is not a QuadMesh.

    Examples
    --------
    >>> result = ge.union([ge.grid(3, 1), ge.grid(2, 2)])
    >>> [ge.is_isomorphic(sm.mesh, ge.grid(3, 2)) for sm in result.supermeshes]
    [True]
    """
    subs = intersection(meshes, fast=fast)
    input_keys = [canonical_key(m) for m in meshes]
    found: dict[bytes, Supermesh] = {}
    tried = failed = 0
    for sub in subs:
        more, t, f = supermeshes_of(sub, input_keys, max_orders)
        tried += t
        failed += f
        for key, sm in more.items():
            found.setdefault(key, sm)
    return UnionResult(tuple(found.values()), subs, tried, failed)
