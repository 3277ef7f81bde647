"""Topological distance between two quad meshes (Oval et al., section 2.2, Algorithm 1).

The distance is the minimal number of strip additions and deletions from one mesh to the
other. With ``n1 >= n2`` strips, it deletes ``n1 - n2 + k`` strips from the larger mesh and
``k`` from the smaller, for k = 0, 1, ..., until both results are isomorphic: they are then a
common *submesh* with ``n0 = n2 - k`` strips and ``d = n1 + n2 - 2 n0`` (eqs. 7-9). Only clean
deletions count (see :mod:`grammar_evo.algebra._search`): no collateral deletion, the same
number of boundaries (hence, at genus 0, the same Euler characteristic) and exactly
``n - |S|`` strips left. Without any common submesh the distance is the maximum
``n1 + n2 - 2`` (eq. 6).

Two searches give the same answer. The *plain* one is Algorithm 1: every pair of clean
deletions is compared with VF2, and isomorphic results are grouped with VF2. The *fast* one
previews the deletions of each mesh once (memoised, see :mod:`grammar_evo.algebra._search`):
sets with a collateral deletion are dropped and the others get a signature (counts of faces,
vertices, edges, boundary edges and poles, and the sorted valences with boundary and pole
flags) without building a mesh. Only the sets whose signature occurs on both sides are
deleted for real, checked for cleanliness and matched by their exact canonical keys (BLISS):
no pairwise test at all.

The number of sets grows combinatorially with the numbers of strips, so a search can be given
a work limit (``max_nodes``: sets previewed or deleted and keys computed) or a time limit
(``max_seconds``), and a ``progress`` callback. At a limit it raises
:class:`~grammar_evo.errors.SearchLimitError` with the bounds established so far: the levels
searched without a submesh raise the lower bound, the maximum distance is the upper one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from itertools import combinations
from math import prod

from grammar_evo.algebra._budget import Budget, SearchProgress
from grammar_evo.algebra._search import (
    Candidate,
    candidates,
    common_signatures,
    group_by_key,
    is_clean,
)
from grammar_evo.grammar.deletion import Deletion, delete_strips
from grammar_evo.mesh.isomorphism import mesh_matcher
from grammar_evo.mesh.polyedges import Polyedge
from grammar_evo.mesh.quadmesh import QuadMesh


@dataclass(frozen=True)
class SubmeshDeletion:
    """One way an input reaches a submesh: a clean deletion and the polyedges it leaves.

    The deletion is made on first access (records found by symmetry are not built until
    needed).

    Attributes
    ----------
    source : QuadMesh
        The input.
    strips : frozenset of int
        The strips deleted from the input.
    """

    source: QuadMesh = field(repr=False)
    strips: frozenset[int]
    _built: Deletion | None = field(default=None, repr=False, compare=False)

    @cached_property
    def deletion(self) -> Deletion:
        """The deletion from the input: ``deletion.mesh`` is this record's own copy of the
        submesh (isomorphic to, not identical with, the other copies) and
        ``deletion.vertex_map`` maps the input's vertices into it."""
        return self._built if self._built is not None else delete_strips(self.source, self.strips)

    @cached_property
    def polyedges(self) -> dict[int, Polyedge]:
        """Deleted strip of the input → the polyedge it collapsed into, in the copy's vertex
        indices, in the addition convention of :mod:`grammar_evo.mesh.polyedges` (closed ones
        repeat their start, pole ends are doubled): adding strips along them restores the
        input. Strips are deleted together, so each polyedge is carried through the other
        deletions."""
        return self.deletion.polyedges

    @property
    def mesh(self) -> QuadMesh:
        """This record's copy of the submesh."""
        return self.deletion.mesh

    @property
    def vertex_map(self) -> dict[int, int]:
        """Input vertex → vertex of the copy, for the surviving vertices."""
        return self.deletion.vertex_map


@dataclass(frozen=True)
class Submesh:
    """A common submesh, one isomorphism class, with every way the inputs reach it.

    Attributes
    ----------
    mesh : QuadMesh
        The representative: the copy of ``records[0][0]``.
    records : tuple of tuple of SubmeshDeletion
        For each input, in input order, every clean deletion of that input whose result is
        isomorphic to ``mesh``, sorted by deleted strips.
    """

    mesh: QuadMesh
    records: tuple[tuple[SubmeshDeletion, ...], ...]

    @property
    def n_strips(self) -> int:
        return self.mesh.n_strips

    @property
    def n_matches(self) -> int:
        """Number of tuples of deletions, one per input, that give this submesh."""
        return prod(len(r) for r in self.records)


@dataclass(frozen=True)
class DistanceResult:
    """The result of :func:`distance`.

    Attributes
    ----------
    distance : int
    k : int
        Deletions made in the smaller mesh at the level where submeshes were found; without a
        submesh, the number of levels searched (the smaller mesh's number of strips), as in
        the paper's Table 1.
    n1, n2 : int
        Numbers of strips of the first and second input (in call order).
    n0 : int or None
        Number of strips of the submeshes; None without a submesh.
    submeshes : tuple of Submesh
        All non-isomorphic submeshes found at level k, each with its deletion records for the
        two inputs in call order; empty at the maximum distance.
    n_checks : int
        Plain search: VF2 tests between a deletion result of one mesh and one of the other
        (the paper's count; the VF2 tests grouping isomorphic submeshes are not counted).
        Fast search: canonical keys computed, i.e. clean deletions whose signature occurs on
        the other side (each a full isomorphism-class computation).
    n_candidate_pairs : int
        Plain search: pairs of clean deletions (one per mesh) at the levels searched, equal
        to ``n_checks``. Fast search: pairs of previewed sets without collateral deletion (a
        superset of the clean ones: their cleanliness is only checked when signatures
        match).
    fast : bool
        Which search produced the result.
    """

    distance: int
    k: int
    n1: int
    n2: int
    n0: int | None
    submeshes: tuple[Submesh, ...]
    n_checks: int
    n_candidate_pairs: int
    fast: bool

    @property
    def n_matches(self) -> int:
        """Number of pairs of deletions giving isomorphic results (the paper's count of
        submeshes before grouping them by isomorphism)."""
        return sum(s.n_matches for s in self.submeshes)


def _vf2(a: QuadMesh, b: QuadMesh) -> bool:
    # the plain algorithm counts every VF2 call, so it skips is_isomorphic's pre-checks
    return mesh_matcher(a, b).is_isomorphic()


def _level_plain(big: QuadMesh, small: QuadMesh, k_big: int, k_small: int, budget: Budget):
    """Algorithm 1 at one level: every pair of clean deletions, compared with VF2."""
    classes: list[tuple[QuadMesh, dict, dict]] = []
    checks = 0
    for s1 in combinations(range(big.n_strips), k_big):
        budget.tick()
        d1 = delete_strips(big, s1)
        if not is_clean(big, d1):
            continue
        for s2 in combinations(range(small.n_strips), k_small):
            budget.tick()
            d2 = delete_strips(small, s2)
            if not is_clean(small, d2):
                continue
            checks += 1
            if not _vf2(d1.mesh, d2.mesh):
                continue
            for rep, rec1, rec2 in classes:
                if d1.strips in rec1 or _vf2(rep, d1.mesh):
                    rec1.setdefault(d1.strips, d1)
                    rec2.setdefault(d2.strips, d2)
                    break
            else:
                classes.append((d1.mesh, {d1.strips: d1}, {d2.strips: d2}))
    groups = [
        (
            [SubmeshDeletion(big, d.strips, d) for d in r1.values()],
            [SubmeshDeletion(small, d.strips, d) for d in r2.values()],
        )
        for _, r1, r2 in classes
    ]
    return groups, checks, checks


def _level_fast(big: QuadMesh, small: QuadMesh, k_big: int, k_small: int, budget: Budget):
    """One level by previewed signatures and canonical keys; the smaller side first, to skip
    the larger enumeration when the smaller one has no candidate."""
    side_small = candidates(small, k_small, budget)
    if not side_small:
        return [], 0, 0
    side_big = candidates(big, k_big, budget)
    pairs = len(side_big) * len(side_small)
    common = common_signatures(side_big, side_small)
    if not common:
        return [], 0, pairs
    g_big, n_big = group_by_key(big, side_big, common, budget)
    g_small, n_small = group_by_key(small, side_small, common, budget)
    groups = [
        ([as_record(big, c) for c in g_big[key]], [as_record(small, c) for c in g_small[key]])
        for key in g_big.keys() & g_small.keys()
    ]
    return groups, n_big + n_small, pairs


def as_record(mesh: QuadMesh, c: Candidate) -> SubmeshDeletion:
    """The record of a candidate, reusing its deletion when it was built."""
    return SubmeshDeletion(mesh, frozenset(c.strips), c.built)


def make_submeshes(groups) -> tuple[Submesh, ...]:
    """Build sorted :class:`Submesh` values from groups of records, one list per input.

    Each group's records are sorted by deleted strips; groups are sorted by the first record
    of each input, which makes the output independent of the search that found them.
    """
    subs = []
    for group in groups:
        records = tuple(tuple(sorted(g, key=lambda r: tuple(sorted(r.strips)))) for g in group)
        subs.append(Submesh(records[0][0].mesh, records))
    subs.sort(key=lambda s: tuple(tuple(sorted(r[0].strips)) for r in s.records))
    return tuple(subs)


def check_same_space(meshes) -> None:
    """Raise ``ValueError`` unless every mesh is a QuadMesh with the first one's number of
    boundaries (the distance is defined within one space ``E_{g,N}``)."""
    for i, m in enumerate(meshes):
        if not isinstance(m, QuadMesh):
            raise TypeError(f"input {i} is a {type(m).__name__}, not a QuadMesh")
    n = meshes[0].n_boundaries
    for i, m in enumerate(meshes):
        if m.n_boundaries != n:
            raise ValueError(
                f"input {i} has {m.n_boundaries} boundaries but input 0 has {n}: the distance "
                "is defined between meshes with the same number of boundaries"
            )


def distance(
    a: QuadMesh,
    b: QuadMesh,
    fast: bool = True,
    *,
    max_nodes: int | None = None,
    max_seconds: float | None = None,
    progress: Callable[[SearchProgress], None] | None = None,
    progress_every: int = 1000,
) -> DistanceResult:
    """Return the topological distance between ``a`` and ``b`` with their submeshes.

    Parameters
    ----------
    a, b : QuadMesh
    fast : bool
        True for the signature and canonical-key search, False for the plain Algorithm 1
        with VF2; both return the same distance, k, n0 and submeshes.
    max_nodes : int, optional
        Stop after this many work units: sets of strips previewed (fast) or deleted (plain),
        and deletions keyed (fast). Memoised previews from earlier calls cost nothing.
    max_seconds : float, optional
        Stop after this much wall time.
    progress : callable, optional
        Called with a :class:`SearchProgress` at the start of each level and every
        ``progress_every`` work units.
    progress_every : int
        Work units between two progress reports.

    Returns
    -------
    DistanceResult

    Raises
    ------
    TypeError
        If an input is not a QuadMesh.
    ValueError
        If the inputs have different numbers of boundaries, or a limit is negative.
    SearchLimitError
        If a limit is reached first; its ``lower_bound`` and ``upper_bound`` bound the
        distance (the levels before its ``level`` were searched in full).

    Examples
    --------
    >>> result = ge.distance(ge.grid(3, 1), ge.grid(2, 2))  # 4 strips each, a 2 x 1 in common
    >>> result.distance, result.n0
    (2, 3)
    """
    check_same_space([a, b])
    n1, n2 = a.n_strips, b.n_strips
    swapped = n1 < n2
    big, small = (b, a) if swapped else (a, b)
    nb, ns = big.n_strips, small.n_strips
    budget = Budget(
        max_nodes, max_seconds, progress, progress_every, n_levels=ns, upper_bound=n1 + n2 - 2
    )
    level = _level_fast if fast else _level_plain
    checks = pairs = 0
    for k in range(ns):
        # no submesh at the levels below k: the distance is at least this level's
        budget.level, budget.lower_bound = k, nb - ns + 2 * k
        budget.report()
        groups, c, p = level(big, small, nb - ns + k, k, budget)
        checks += c
        pairs += p
        if groups:
            if swapped:
                groups = [(g_small, g_big) for g_big, g_small in groups]
            return DistanceResult(
                nb - ns + 2 * k,
                k,
                n1,
                n2,
                ns - k,
                make_submeshes(groups),
                checks,
                pairs,
                fast,
            )
    return DistanceResult(n1 + n2 - 2, ns, n1, n2, None, (), checks, pairs, fast)
