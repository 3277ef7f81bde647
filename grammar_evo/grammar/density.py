"""Density reduction: drop strips that only add density, as the paper's 2×2 versus 1×1 grid.

A strip is *density only* when deleting it alone keeps a valid mesh with the same boundaries
and Euler characteristic, deletes no other strip, and changes no singular vertex: every singular
vertex maps to a distinct vertex with the same (valence, on boundary, is pole), and the result
has no other singular vertex.

:func:`reduce_density` deletes such strips one at a time until none is left. At each step the
strip deleted is the first density-only one in an order given once by a canonical labelling of
the input's vertices, each strip keeping its place through the deletions: isomorphic inputs are
the same labelled graph under their canonical labels, so they delete corresponding strips and
the result depends on the isomorphism class of the input alone. The order matters: other
orders (the first version's, which labelled each intermediate mesh afresh, or random ones) can
end on a non-isomorphic mesh when density-only strips block one another, as on the courtyard,
where deleting one makes its neighbours change a singular vertex; on grids, discs and annuli
tests find them isomorphic.

A deletion changes the status of the strips near it only, so :func:`reduce_density` checks
only those again, and it checks and deletes simple strips in place, on a working mesh
(:mod:`grammar_evo.grammar._density_patch`), rather than rebuilding the mesh at every step:
a 300 × 300 grid takes seconds instead of minutes.
"""

from __future__ import annotations

import heapq

from grammar_evo.grammar._density_patch import GLOBAL, NEVER, WorkingMesh
from grammar_evo.grammar.deletion import (
    Deletion,
    _collapse_face,
    delete_strips,
    surviving_strips,
)
from grammar_evo.mesh.isomorphism import canonical_labels
from grammar_evo.mesh.quadmesh import QuadMesh, face_cycle
from grammar_evo.mesh.unionfind import least_members


def is_density_deletion(mesh: QuadMesh, deletion: Deletion) -> bool:
    """Return True when ``deletion`` (of one strip of ``mesh``) changes no singular vertex."""
    if not deletion.keeps_topology or deletion.collateral or len(deletion.strips) != 1:
        return False
    new = deletion.mesh
    vmap = deletion.vertex_map
    images = set()
    for v in mesh.singularities:
        w = vmap.get(v)
        if w is None or w in images:
            return False
        if new.singularity_signature(w) != mesh.singularity_signature(v):
            return False
        images.add(w)
    return images == set(new.singularities)


def _may_be_density(mesh: QuadMesh, s: int) -> bool:
    """A necessary condition for strip ``s`` to be density only, read off the mesh without
    deleting anything: no collateral strip, no neighbour losing an edge, and each merged
    vertex with the signature of its one singular member (or regular without one).

    Degenerate cases these checks cannot judge locally (a kept face with two merged corners)
    are judged from the merged faces by :func:`_merged_signatures_kept`, which in practice
    rejects most of them; the full deletion decides the rest.
    """
    structure = mesh.strips
    strip = structure.strips[s]
    faces = set(strip.faces)
    for other in {o for f in faces for o in structure.face_strips[f]} - {s}:
        if faces.issuperset(structure.strips[other].faces):
            return False
    root = _merge_rungs(strip.rungs)
    get = root.get
    mapped = {}  # each kept face with a rung corner, its corners as their merged vertices
    for f in {f for v in root for f in mesh.vertex_faces(v)} - faces:
        a, b, c, d = mesh.faces[f]
        mapped[f] = (get(a, a), get(b, b), get(c, c), get(d, d))
    cycles = mesh.cycles
    if any(len(set(g)) < len(cycles[f]) for f, g in mapped.items()):
        return _merged_signatures_kept(mesh, root, faces, mapped)
    return _groups_keep_signatures(mesh, root)


def _merge_rungs(rungs) -> dict[int, int]:
    """Map each vertex of the rungs to the least vertex it merges with."""
    rungs = list(rungs)
    classes = least_members(1 + max((max(r) for r in rungs), default=-1), rungs)
    return {v: classes[v] for r in rungs for v in r}


def _groups_keep_signatures(mesh: QuadMesh, root: dict[int, int]) -> bool:
    """Whether each merged vertex, its neighbours merged, has the signature of its one
    singular member (regular without one), and no vertex next to the rungs sees two of its
    neighbours merge; exact when no kept face has two merged corners."""
    members: dict[int, list[int]] = {}
    for v, r in root.items():
        members.setdefault(r, []).append(v)
    nbrs = mesh.vertex_neighbours
    singular = set(mesh.singularities)
    bnd = mesh.boundary_vertices
    poles = mesh.poles
    for r, group in members.items():
        merged = {root.get(x, x) for v in group for x in nbrs(v)} - {r}
        signature = (len(merged), any(v in bnd for v in group), any(v in poles for v in group))
        special = [v for v in group if v in singular]
        if len(special) > 1:
            return False
        if special:
            if signature != mesh.singularity_signature(special[0]):
                return False
        elif signature[2] or signature[0] != (3 if signature[1] else 4):
            return False
    beside = {x for v in root for x in nbrs(v)} - root.keys()
    return all(len({root.get(y, y) for y in nbrs(x)}) == len(nbrs(x)) for x in beside)


def _merged_signatures_kept(
    mesh: QuadMesh,
    root: dict[int, int],
    faces: set[int],
    mapped: dict[int, tuple[int, int, int, int]],
) -> bool:
    """Whether deleting the strip of ``faces`` (rung vertices merging as in ``root``, kept
    faces with a rung corner ``mapped`` to merged vertices) keeps every singular vertex,
    computed from the merged faces themselves. False only when the deletion is not density
    only: its result is then invalid, or it has a vertex whose (valence, on boundary, is
    pole) differs.

    Only vertices of mapped faces can change. In a valid mesh a vertex of k faces has k
    distinct neighbours inside and k + 1 on the boundary, and a pole is doubled in a face.
    """
    merged_faces = {f: _collapse_face(g) for f, g in mapped.items()}
    groups: dict[int, list[int]] = {}
    for v, r in root.items():
        groups.setdefault(r, []).append(v)
    affected = groups.keys() | {v for g in mapped.values() for v in g}
    singular = set(mesh.singularities)
    for w in affected:
        group = groups.get(w, [w])  # a vertex off the rungs merges with no other
        special = [v for v in group if v in singular]
        if len(special) > 1:
            return False
        around: dict[int, tuple[int, ...]] = {}
        for v in group:
            for f in mesh.vertex_faces(v):
                if f not in faces:
                    face = merged_faces[f] if f in mapped else mesh.faces[f]
                    if face is not None:
                        around[f] = face
        if not around:
            if special:
                return False
            continue
        neighbours = set()
        pole = False
        for face in around.values():
            cycle = face_cycle(face)
            i = cycle.index(w)
            neighbours.add(cycle[i - 1])
            neighbours.add(cycle[(i + 1) % len(cycle)])
            pole = pole or face[3] == w == face[2]
        valence = len(neighbours)
        if valence not in (len(around), len(around) + 1):
            return False  # not a fan: the result is invalid
        on_boundary = valence == len(around) + 1
        if special:
            if (valence, on_boundary, pole) != mesh.singularity_signature(special[0]):
                return False
        elif pole or valence != (3 if on_boundary else 4):
            return False
    return True


def density_strips(mesh: QuadMesh) -> tuple[int, ...]:
    """Return the strips of ``mesh`` that are density only."""
    return tuple(
        s
        for s in range(mesh.n_strips)
        if _may_be_density(mesh, s) and is_density_deletion(mesh, delete_strips(mesh, [s]))
    )


def _canonical_strip_order(mesh: QuadMesh) -> list[int]:
    """Strips ordered by their least rung under the canonical vertex labels."""
    labels = canonical_labels(mesh).tolist()

    def name(s: int) -> tuple[int, int]:
        pairs = ((labels[a], labels[b]) for a, b in mesh.strips[s].rungs if a != b)
        return min((p, q) if p < q else (q, p) for p, q in pairs)

    return sorted(range(mesh.n_strips), key=name)


def _never_density(mesh: QuadMesh) -> set[int]:
    """The strips of ``mesh`` that no sequence of density-only deletions makes density only:
    those with a rung between two singular vertices (its deletion would merge them) and
    those whose deletion takes another strip along (all of whose faces it crosses).

    Both stay so: a density-only deletion keeps every singular vertex singular, maps two
    distinct ones to distinct ones and keeps the faces beside it in their strips, so the
    rung's image joins the images of its ends and a strip inside another stays inside it.
    """
    singular = set(mesh.singularities)
    structure = mesh.strips
    face_strips = structure.face_strips
    never = set()
    for t, strip in enumerate(structure.strips):
        if any(a in singular and b in singular and a != b for a, b in strip.rungs):
            never.add(t)
        around = set(face_strips[strip.faces[0]])
        for f in strip.faces[1:]:
            around.intersection_update(face_strips[f])
            if len(around) == 1:
                break  # t alone: no strip crosses every face of t
        never.update(around - {t})  # a strip crossing every face of t
    return never


LOOK_FIRST_FACES = 40
"""Up to this many faces, :func:`reduce_density` looks for a density-only strip before it
labels the mesh. On larger meshes of the problems there nearly always is one, and the strips
checked before it is found are often checked again after it goes: labelling first is faster.
Either way the result is the same."""


def reduce_density(mesh: QuadMesh) -> QuadMesh:
    """Return ``mesh`` with density-only strips deleted until none is left.

    Strips are ordered once, by their least rung under the canonical vertex labels of
    ``mesh``, and keep their place through the deletions; each step deletes the first
    density-only strip in that order, so isomorphic inputs make corresponding choices and
    reach isomorphic results. (Should a deletion not map the other strips one to one onto
    the new mesh's, the new mesh's strips are ordered afresh by its canonical labels.)

    The order matters only when a strip is density only: on a small mesh (up to
    :data:`LOOK_FIRST_FACES` faces) the strips are first checked in any order, and the
    labelling, the larger part of the work there, is made only once one is found. Only the
    strips near a deleted one can change status, so after a deletion only they are checked
    again; simple strips are checked and deleted in place on a
    :class:`~grammar_evo.grammar._density_patch.WorkingMesh`, the others on the full mesh.
    A strip that merges two singular vertices or takes another along is never checked
    again: no density-only deletion changes that (see :func:`_never_density`).

    Examples
    --------
    >>> ge.reduce_density(ge.grid(3, 2)).n_faces  # every strip of a grid is density only
    1
    >>> ge.reduce_density(ge.pole_disc(4)).n_faces  # deleting a strip here would change the pole
    4
    """
    work = WorkingMesh(mesh)
    never = _never_density(mesh)
    queued = set(work.strips) - never
    far: set[int] = set()  # strips rejected for a reason a deletion anywhere can change
    known = {}
    if mesh.n_faces <= LOOK_FIRST_FACES:
        known = _first_candidate(work, queued, never, far)
        if not known:
            return mesh  # no strip is density only: the order never mattered
    rank = {s: i for i, s in enumerate(_canonical_strip_order(mesh))}
    return _ordered_reduction(work, rank, queued, never, far, known)


def _first_candidate(work: WorkingMesh, queued: set[int], never: set[int], far: set[int]):
    """Check the ``queued`` strips of ``work``, in an order of no consequence, until one is
    density only or needs the full mesh; return its verdict (strip → Change or None; empty
    if there is none), having taken every rejected strip out of ``queued`` (into ``never``
    or ``far`` as its verdict says).

    Longer strips first: on the problems' meshes they are more often density only, and the
    strips checked here before one is found may have to be checked again after it goes."""
    for s in sorted(queued, key=lambda t: (-len(work.strip_faces[t]), t)):
        verdict = work.check(s)
        if verdict is None or (verdict and verdict not in (NEVER, GLOBAL)):
            return {s: verdict}
        if verdict is NEVER:
            never.add(s)
        elif verdict is GLOBAL:
            far.add(s)
        queued.discard(s)
    return {}


def _ordered_reduction(work, rank, queued, never, far, known) -> QuadMesh:
    """The reduction from ``work`` on, strips taken in ``rank`` order: ``queued`` the strips
    to check, ``known`` the verdicts already found on ``work`` as it is."""
    heap = sorted((rank[s], s) for s in queued)
    while heap:
        _, s = heapq.heappop(heap)
        queued.discard(s)
        verdict = known.pop(s) if s in known else work.check(s)
        if verdict is None:
            current = work.mesh()
            t = work.mesh_strip(s)
            if not _may_be_density(current, t):
                continue
            deletion = delete_strips(current, [t])
            if not is_density_deletion(current, deletion):
                far.add(s)
                continue
            known.clear()
            moved = _carried(current, deletion, work, s)
            work = WorkingMesh(deletion.mesh)
            never = _never_density(deletion.mesh)
            if moved is None:  # the strips do not map one to one: rank them afresh
                rank = {t: i for i, t in enumerate(_canonical_strip_order(deletion.mesh))}
                queued, far = set(rank) - never, set()
            else:
                rank = {moved[t]: r for t, r in rank.items() if t != s}
                near = work.near(
                    {
                        deletion.vertex_map[v]
                        for rung in deletion.rungs[t]
                        for v in rung
                        if v in deletion.vertex_map
                    }
                )
                queued = ({moved[t] for t in queued | far} | near) - never
                far = set()
            heap = sorted((rank[t], t) for t in queued)
            continue
        if verdict is NEVER:
            never.add(s)
        elif verdict is GLOBAL:
            far.add(s)
        elif verdict:
            known.clear()
            del rank[s]
            wanted = work.strip_faces.keys() - queued - never - far - {s}
            for t in (work.apply(verdict, wanted) | far) - queued - never:
                heapq.heappush(heap, (rank[t], t))
                queued.add(t)
            far.clear()
    return work.mesh()


def _carried(
    current: QuadMesh, deletion: Deletion, work: WorkingMesh, s: int
) -> dict[int, int] | None:
    """Each strip of ``work`` but ``s`` → its strip in the result of ``deletion`` (of strip
    ``s``, made on ``current``, the mesh of ``work``), or None unless that is one to one onto
    the new strips."""
    survivors = surviving_strips(current, deletion)
    moved = {}
    for t in work.strips:
        if t != s:
            new = survivors.get(work.mesh_strip(t))
            if new is None:
                return None
            moved[t] = new
    if len(set(moved.values())) != len(moved) or len(moved) != deletion.mesh.n_strips:
        return None
    return moved
