"""Search machinery shared by the algebra: clean strip deletions, signatures and keys.

A deletion is *clean* when it is a single rule application in the sense of the paper's
Algorithm 1: the result is a valid mesh, no other strip is deleted collaterally, the number of
boundaries is unchanged and the result has exactly ``n - |S|`` strips (so that deleting ``|S|``
strips counts ``|S|`` rules). Because every mesh here has genus 0, an unchanged number of
boundaries also means an unchanged Euler characteristic (chi = 2 - 2g - b): the space
``E_{g,N}`` of the distance is preserved, and deletions that would leave it are skipped.

The fast search does not build every deletion. For each set of strips it first *previews* the
deletion: it merges the rungs of the strips (as :func:`grammar_evo.grammar.deletion.delete_strips`
does), collapses the remaining faces and reads off, without building a mesh, whether another
strip loses all its faces (collateral: the set is dropped) and a *signature*: the numbers of
faces, vertices, edges, boundary edges and poles and the sorted (valence, on boundary, is pole)
of the vertices. For a valid result the signature is that of the result mesh
(:func:`mesh_signature`), so isomorphic results have equal signatures. Only sets whose
signature also occurs on the other side are deleted for real, checked for cleanliness and
given their exact canonical key. Previews are memoised per mesh and size (bounded LRU, keyed
by faces and positions), their deletions and keys on first demand.

Symmetry is used too: the automorphisms of a mesh (BLISS generators of its labelled edge graph
that map strips onto strips) map a set of strips to sets whose deletions are isomorphic, with
the same cleanliness and key. Only one set per orbit is deleted and keyed; the others join its
group without being built. Likewise, sets whose collapsed faces are the same oriented face
structure up to relabelling (an exact key of the previewed faces, by BLISS) give the same mesh
up to relabelling: only the first is deleted, checked and keyed (deleting any 4 of 6 parallel
strips, say, is done once).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from functools import reduce
from itertools import combinations
from operator import or_

from grammar_evo.algebra._budget import Budget
from grammar_evo.algebra._symmetry import face_key, orbit, strip_symmetries
from grammar_evo.grammar.deletion import Deletion, delete_strips
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.unionfind import least_members

_CACHE_SIZE = 256


def is_clean(mesh: QuadMesh, deletion: Deletion) -> bool:
    """Return True when ``deletion`` (of strips of ``mesh``) is a clean rule application."""
    return (
        deletion.keeps_topology
        and not deletion.collateral
        and deletion.mesh.n_strips == mesh.n_strips - len(deletion.strips)
    )


def _signature(n_faces: int, cycles, poles) -> tuple:
    """The signature of a mesh given by its face cycles (3 or 4 distinct corners) and poles."""
    count: dict[tuple[int, int], int] = {}
    for c in cycles:
        k = len(c)
        for i in range(k):
            u, v = c[i], c[(i + 1) % k]
            e = (u, v) if u < v else (v, u)
            count[e] = count.get(e, 0) + 1
    degree: dict[int, int] = {}
    bnd = set()
    n_bnd = 0
    for (u, v), n in count.items():
        degree[u] = degree.get(u, 0) + 1
        degree[v] = degree.get(v, 0) + 1
        if n == 1:
            n_bnd += 1
            bnd.add(u)
            bnd.add(v)
    vertex_sig = sorted((d, v in bnd, v in poles) for v, d in degree.items())
    # starts with the coarse part (faces, vertices, poles) of the preview
    return (n_faces, len(degree), len(poles), len(count), n_bnd, tuple(vertex_sig))


def mesh_signature(mesh: QuadMesh) -> tuple:
    """Return the signature of ``mesh``: equal for isomorphic meshes, and equal to the
    signature of the preview of any deletion whose result is ``mesh``."""
    return _signature(mesh.n_faces, mesh.cycles, mesh.poles)


@dataclass(frozen=True)
class _Prepared:
    """What the previews of one mesh need, computed once."""

    mesh: QuadMesh
    face_masks: tuple[int, ...]  # strip -> bit mask of its faces
    rungs: tuple[tuple[tuple[int, int], ...], ...]  # strip -> its non-degenerate rungs
    all_faces: int


def _prepare(mesh: QuadMesh) -> _Prepared:
    strips = mesh.strips.strips
    masks = tuple(reduce(or_, (1 << f for f in s.faces), 0) for s in strips)
    rungs = tuple(tuple(r for r in s.rungs if r[0] != r[1]) for s in strips)
    return _Prepared(mesh, masks, rungs, (1 << mesh.n_faces) - 1)


def _preview(p: _Prepared, strips: tuple[int, ...]):
    """Return ``(coarse signature, face cycles, poles)`` of deleting ``strips``, or None when
    the result has no face or another strip loses all its faces (so it is not clean)."""
    gone = 0
    for s in strips:
        gone |= p.face_masks[s]
    if gone == p.all_faces:
        return None
    chosen = set(strips)
    for t, mask in enumerate(p.face_masks):
        if t not in chosen and not mask & ~gone:
            return None
    root = least_members(p.mesh.n_vertices, [r for s in strips for r in p.rungs[s]])
    cycles = []
    poles = set()
    alive = 0
    faces = p.mesh.faces
    for fi in range(len(faces)):
        if gone >> fi & 1:
            continue
        f0, f1, f2, f3 = faces[fi]
        a, b, c, d = root[f0], root[f1], root[f2], root[f3]
        distinct = len({a, b, c, d})
        if distinct == 4:
            cycles.append((a, b, c, d))
        elif distinct == 3:
            # as in delete_strips: only a doubled pair of neighbouring corners is a pole
            f = (a, b, c, d)
            i = next((i for i in range(4) if f[i] == f[(i + 1) % 4]), None)
            if i is None:
                continue
            poles.add(f[i])
            cycles.append((f[(i + 1) % 4], f[(i + 2) % 4], f[(i + 3) % 4]))
        else:
            continue
        alive |= 1 << fi
    for t, mask in enumerate(p.face_masks):
        if t not in chosen and not mask & alive:
            return None
    n_vertices = len({v for c in cycles for v in c})
    return (len(cycles), n_vertices, len(poles)), cycles, poles


def _collapsed_faces(mesh: QuadMesh) -> tuple[list[tuple[int, ...]], frozenset[int]]:
    """The faces of a mesh as cycles in the preview's convention (pole first)."""
    cycles = [(f[2], f[0], f[1]) if f[2] == f[3] else f for f in mesh.faces]
    return cycles, mesh.poles


@dataclass
class Candidate:
    """A set of strips whose deletion previews well (no collateral, some face left), with
    the coarse part of its signature; the full signature, the deletion, its cleanliness and
    its canonical key come on demand."""

    mesh: QuadMesh = field(repr=False)
    strips: tuple[int, ...]
    coarse: tuple = field(repr=False)
    _collapsed: tuple | None = field(default=None, repr=False)  # (cycles, poles)
    _signature: tuple | None = field(default=None, repr=False)
    _deletion: Deletion | None = field(default=None, repr=False)
    _key: bytes | None = field(default=None, repr=False)
    _face_key: bytes | None = field(default=None, repr=False)

    @property
    def signature(self) -> tuple:
        """The full signature, computed once."""
        if self._signature is None:
            cycles, poles = self._collapsed
            self._signature = _signature(len(cycles), cycles, poles)
        return self._signature

    def face_key(self) -> bytes:
        """A canonical key of the collapsed faces as an oriented face structure (computed
        once): equal face keys mean results that are the same mesh up to relabelling, so
        they are valid, clean and isomorphic alike."""
        if self._face_key is None:
            self._face_key = face_key(*self._collapsed)
        return self._face_key

    @property
    def deletion(self) -> Deletion:
        """The deletion, made once."""
        if self._deletion is None:
            self._deletion = delete_strips(self.mesh, self.strips)
        return self._deletion

    @property
    def built(self) -> Deletion | None:
        """The deletion if it was made, else None."""
        return self._deletion

    @property
    def clean(self) -> bool:
        return is_clean(self.mesh, self.deletion)

    def key(self) -> bytes:
        """The canonical key of the result, computed once (the deletion must be clean)."""
        if self._key is None:
            self._key = canonical_key(self.deletion.mesh)
        return self._key


_memo: OrderedDict[tuple, object] = OrderedDict()


def _memoised(key: tuple, make):
    hit = _memo.get(key)
    if hit is None:
        hit = _memo[key] = make()
        if len(_memo) > _CACHE_SIZE:
            _memo.popitem(last=False)
    else:
        _memo.move_to_end(key)
    return hit


def candidates(mesh: QuadMesh, size: int, budget: Budget | None = None) -> tuple[Candidate, ...]:
    """Return the sets of ``size`` strips of ``mesh`` whose deletion previews well, in
    lexicographic order (memoised). Every clean deletion of ``size`` strips is among them.
    Each set previewed is a unit of ``budget``; an enumeration cut short is not memoised.

    Raises
    ------
    ValueError
        If ``size`` is negative.
    SearchLimitError
        If ``budget`` runs out.
    """
    tick = (budget or Budget()).tick
    if size < 0:
        raise ValueError(f"cannot delete a negative number of strips ({size})")
    ident = (mesh.faces, mesh.vertices.tobytes())

    def make() -> tuple[Candidate, ...]:
        if size >= mesh.n_strips:
            return ()
        if size == 0:
            sig = mesh_signature(mesh)
            return (Candidate(mesh, (), sig[:3], _collapsed_faces(mesh), sig),)
        p = _memoised((ident, "prepared"), lambda: _prepare(mesh))
        out = []
        for strips in combinations(range(mesh.n_strips), size):
            tick()
            preview = _preview(p, strips)
            if preview is not None:
                coarse, cycles, poles = preview
                out.append(Candidate(mesh, strips, coarse, (cycles, poles)))
        return tuple(out)

    return _memoised((ident, size), make)


def common_signatures(a, b) -> set:
    """Return the full signatures found among both candidate lists, computing them only
    where the coarse parts match."""
    coarse = {c.coarse for c in a} & {c.coarse for c in b}
    if not coarse:
        return set()
    return {c.signature for c in a if c.coarse in coarse} & {
        c.signature for c in b if c.coarse in coarse
    }


def clear_cache() -> None:
    """Forget every memoised preview, deletion and key (for benchmarks timing cold runs)."""
    _memo.clear()


def group_by_key(
    mesh: QuadMesh, cands, wanted: set, budget: Budget | None = None
) -> tuple[dict[bytes, list[Candidate]], int]:
    """Group the clean candidates of ``mesh`` whose signature is in ``wanted`` by canonical
    key, deleting and keying one candidate per orbit of the mesh's symmetries.

    Cleanliness is checked in two steps: validity, collateral deletions and boundaries for
    each deletion made, then the number of strips once per key (it is the same for
    isomorphic results of deleting the same number of strips).

    Each deletion made is a unit of ``budget``.

    Returns
    -------
    (dict, int)
        Key → candidates (built or not), and the number of keys computed.

    Raises
    ------
    SearchLimitError
        If ``budget`` runs out.
    """
    tick = (budget or Budget()).tick
    generators = _memoised(
        ((mesh.faces, mesh.vertices.tobytes()), "symmetries"), lambda: strip_symmetries(mesh)
    )
    index = {c.strips: c for c in cands}
    coarse = {w[:3] for w in wanted}
    done: set[tuple[int, ...]] = set()
    by_faces: dict[bytes, bytes | None] = {}  # face key -> mesh key, None if not clean
    groups: dict[bytes, list[Candidate]] = {}
    looked_up = 0
    for c in cands:
        if c.coarse not in coarse or c.strips in done or c.signature not in wanted:
            continue
        members = orbit(c.strips, generators)
        done |= members
        fk = c.face_key()
        if fk not in by_faces:
            tick()
            d = c.deletion
            by_faces[fk] = None
            if d.keeps_topology and not d.collateral:
                looked_up += 1
                by_faces[fk] = c.key()
        key = by_faces[fk]
        if key is not None:
            # every member previews like c, so it is a candidate too
            group = groups.setdefault(key, [])
            group.extend(index[m] for m in sorted(members))
    # the number of strips is the same for isomorphic results of deleting as many strips
    for key in [k for k, g in groups.items() if not next(c for c in g if c.built).clean]:
        del groups[key]
    return groups, looked_up
