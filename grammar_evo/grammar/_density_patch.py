"""The working mesh of density reduction: strip deletions checked and made in place, locally.

:func:`grammar_evo.grammar.density.reduce_density` deletes strips one by one. Rebuilding the
mesh at each step costs a pass over all of it, so a long reduction is quadratic. A
:class:`WorkingMesh` keeps the faces, the faces of each vertex, the strips of each face, the
boundary half-edges, vertex signatures and positions in dictionaries, and checks and makes a
deletion by touching only the faces around the strip.

It does so for *simple* strips, the usual case: not self-crossing, no pseudo-quad, all rung
vertices distinct, and no face beside the strip with two corners that merge. Deleting a simple
strip then keeps every other face a face and every other strip one strip, and the result is a
valid mesh exactly when every vertex around the strip is one fan with each directed edge run
once: it stays connected (no collateral deletion means each face of the strip has a face beside
it, which joins its two merged rungs), so with the Euler characteristic and the number of
boundaries kept it stays of genus 0. The checks read the faces within two rings of the strip;
the number of boundaries, the only global quantity, is counted by walking the boundary loops
the strip touches. A strip ending at a pole is never density only (two neighbours of the pole
merge, so its valence drops) and is rejected in place too. For other strips
:meth:`WorkingMesh.check` answers None and the caller decides on the full mesh.

After a deletion only the strips with a face within two rings of the faces around the merged
vertices (:meth:`WorkingMesh.near`) can change status: those are all the faces a check of
theirs reads that the deletion changed. A strip rejected for a global reason (the number of
boundaries here, anything on the full mesh) is checked again after every deletion.

Vertex and face numbers are those of the mesh the working mesh started from; :meth:`mesh`
renumbers them in order, as :func:`~grammar_evo.grammar.deletion.delete_strips` does, and
merged vertices are placed as it places them, so the result is the mesh that deleting the same
strips one after another gives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grammar_evo.grammar._density_fans import _fan, _fan_shape, _merge_faces
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.unionfind import least_members

GLOBAL = "global"  # rejected for a reason far from the strip: the number of boundaries
NEVER = "never"  # rejected for a reason no density-only deletion undoes


_REGULAR = frozenset({(4, False, False), (3, True, False)})


def _is_regular(sig: tuple[int, bool, bool]) -> bool:
    return sig in _REGULAR  # not a pole, of valence 4 inside and 3 on the boundary


def _rank(sig: tuple[int, bool, bool]) -> int:
    """Priority of a vertex's position in a merge, as in ``delete_strips``."""
    valence, on_boundary, _ = sig
    if on_boundary:
        return 3 if valence != 3 else 2
    return int(not _is_regular(sig))


@dataclass
class Change:
    """An accepted deletion, as :meth:`WorkingMesh.check` found it."""

    strip: int
    faces: frozenset[int]
    rungs: tuple[tuple[int, int], ...]
    mapped: dict[int, tuple[int, ...]]  # kept face beside the strip -> its merged corners
    signatures: dict[int, tuple[int, bool, bool]]  # changed vertex -> its new signature
    gone: frozenset[int]  # merged classes left without a face
    old_boundary: tuple[tuple[int, int], ...]
    new_boundary: tuple[tuple[int, int], ...]


class WorkingMesh:
    """A mesh being reduced, in dictionaries that a strip deletion updates locally."""

    def __init__(self, mesh: QuadMesh):
        self.faces = dict(enumerate(mesh.faces))
        around: list[set[int]] = [set() for _ in range(mesh.n_vertices)]
        for fi, (a, b, c, d) in enumerate(mesh.faces):
            around[a].add(fi)
            around[b].add(fi)
            around[c].add(fi)
            around[d].add(fi)
        self.vertex_faces: dict[int, set[int]] = dict(enumerate(around))  # each in a face
        structure = mesh.strips
        self.face_strips = dict(enumerate(structure.face_strips))
        self.strip_faces = {s: set(strip.faces) for s, strip in enumerate(structure.strips)}
        self.next_boundary = dict(mesh.boundary_halfedges)
        self.prev_boundary = {v: u for u, v in self.next_boundary.items()}
        valences, bnd, poles = mesh.valences, mesh.boundary_vertices, mesh.poles
        self.signatures = {v: (k, v in bnd, v in poles) for v, k in enumerate(valences)}
        self.positions = dict(enumerate(mesh.vertices.tolist()))
        self._mesh: QuadMesh | None = mesh
        self._face_rank = {f: f for f in self.faces}

    # ------------------------------------------------------------------ output
    def mesh(self) -> QuadMesh:
        """The current mesh, vertices and faces renumbered in order (cached until a change)."""
        if self._mesh is None:
            vertices = sorted(self.vertex_faces)
            index = {v: i for i, v in enumerate(vertices)}
            order = sorted(self.faces)
            faces = tuple(tuple(index[v] for v in self.faces[f]) for f in order)
            xyz = np.array([self.positions[v] for v in vertices], dtype=float).reshape(-1, 3)
            self._mesh = QuadMesh._from_normalised(xyz, faces, trusted=True)  # all checked
            self._face_rank = {f: i for i, f in enumerate(order)}
        return self._mesh

    def mesh_strip(self, s: int) -> int:
        """The number of strip ``s`` in :meth:`mesh`."""
        mesh = self.mesh()
        f = min(self.strip_faces[s])
        return mesh.strips.face_strips[self._face_rank[f]][self.face_strips[f].index(s)]

    @property
    def strips(self) -> list[int]:
        return list(self.strip_faces)

    # ------------------------------------------------------------------ checking
    def check(self, s: int) -> Change | bool | str | None:
        """Whether deleting strip ``s`` alone is density only.

        Returns
        -------
        Change, False, NEVER, GLOBAL or None
            The deletion when it is; :data:`NEVER` when it merges two singular vertices or
            deletes another strip along (for good: see ``density._never_density``); False
            when it is not for another reason read off the faces within two rings of the
            strip; :data:`GLOBAL` when it would change the number of boundaries; None when
            the strip is not simple (see the module docstring).
        """
        faces = self.faces
        gone = frozenset(self.strip_faces[s])
        rungs = set()
        pole_ends = set()
        for g in gone:
            pair = self.face_strips[g]
            face = faces[g]
            if pair[0] == pair[1]:
                return None
            d = pair.index(s)
            if face[2] == face[3]:
                if d:
                    return None  # the strip turns around a pole
                pole_ends.add(face[2])
                rungs.add((face[0], face[1]) if face[0] < face[1] else (face[1], face[0]))
                continue
            for a, b in ((face[d], face[d + 1]), (face[d + 2], face[(d + 3) & 3])):
                rungs.add((a, b) if a < b else (b, a))
        root = {v: a for a, b in rungs for v in (a, b)}
        if len(root) != 2 * len(rungs) or not pole_ends.isdisjoint(root):
            # not simple: the full mesh decides, unless two singular vertices merge, which
            # its check rejects at once too (no density-only deletion merges them)
            return False if self._merges_singular(rungs) else None
        if pole_ends:
            # the pole where the strip ends keeps the images of its neighbours in other
            # faces, two of which (the rung before it) merge: its valence drops
            return False
        old = self.signatures
        if any(not _is_regular(old[a]) and not _is_regular(old[b]) for a, b in rungs):
            return NEVER  # two singular vertices merge
        # This also rules out an empty result: each face of the strip is in a second strip
        # (a face twice in one strip was deferred above), whose faces would all be gone.
        for g in gone:
            for t in self.face_strips[g]:
                if t != s and self.strip_faces[t] <= gone:
                    return NEVER  # a collateral deletion
        merged = _merge_faces(faces, root, set().union(*map(self.vertex_faces.get, root)) - gone)
        if merged is None:
            return None
        mapped, runs, fans, poles = merged
        if runs is None:
            return False  # an edge run twice: no valid mesh
        signatures = self._new_signatures(root, rungs, fans, poles, mapped)
        if signatures is None:
            return False
        classes = set(root.values())
        dead = frozenset(c for c in classes if c not in signatures)
        if self._euler_change(root, gone, signatures):
            return False
        old_boundary = {(u, w) for u in root if (w := self.next_boundary.get(u)) is not None}
        old_boundary |= {(u, v) for v in root if (u := self.prev_boundary.get(v)) is not None}
        new_boundary = {
            (u, v) for u, v in runs if (u in classes or v in classes) and (v, u) not in runs
        }
        loops = self._loops_changed(old_boundary, new_boundary)
        if loops is None:
            return None
        if loops:
            return GLOBAL
        return Change(
            s,
            gone,
            tuple(sorted(rungs)),
            mapped,
            signatures,
            dead,
            tuple(sorted(old_boundary)),
            tuple(sorted(new_boundary)),
        )

    def _merges_singular(self, rungs) -> bool:
        """Whether merging the ends of ``rungs`` (transitively) merges two singular
        vertices."""
        classes = least_members(1 + max(max(r) for r in rungs), list(rungs))
        seen = set()
        for v in {v for r in rungs for v in r}:
            if not _is_regular(self.signatures[v]):
                if classes[v] in seen:
                    return True
                seen.add(classes[v])
        return False

    def _new_signatures(self, root, rungs, fans, poles, mapped):
        """New signature of each merged class with a face and each corner beside the strip
        whose fan changes, from the fans :func:`_merge_faces` found; None if one of them is
        not one fan, or if the deletion changes a singular vertex: one vanishes with its
        class or takes another signature, or a regular vertex turns singular.

        A corner off the rungs keeps its fan, renamed, unless it is next to both ends of a
        rung: only then can an edge of it double or its boundary change. With no edge run
        twice (which :func:`_merge_faces` rules out first) both edges are then on the
        boundary, each in one face (an edge inside, in two faces, would run twice with the
        other), so the corner is the boundary vertex between the rung's ends."""
        old = self.signatures
        out: dict[int, tuple[int, bool, bool]] = {}
        step = self.next_boundary.get
        beside = set()
        for a, b in rungs:  # the class of a rung is named by its lesser end, a
            for u, v in ((a, b), (b, a)):
                x = step(u)
                if x is not None and x not in root and step(x) == v:
                    beside.add(x)
            special = old[b] if _is_regular(old[a]) else old[a]  # no two singular here
            after = fans.get(a)
            if after is None:  # a class left without a face vanishes
                if not _is_regular(special):
                    return None
                continue
            fan = _fan_shape(after)
            if fan is None:
                return None
            sig = (*fan, a in poles)
            if sig != special and (not _is_regular(special) or not _is_regular(sig)):
                return None
            out[a] = sig
        for x in beside:
            sig = self._signature(x, self.vertex_faces[x], mapped)
            if sig is None or (sig != old[x] if not _is_regular(old[x]) else not _is_regular(sig)):
                return None
            out[x] = sig
        return out

    def _signature(self, w: int, fs, mapped) -> tuple[int, bool, bool] | None:
        """``(valence, on boundary, is pole)`` of ``w`` amid the faces ``fs`` after the merge
        (``mapped`` faces merged), or None when they are not one fan around it."""
        tuples = [mapped.get(f) or self.faces[f] for f in fs]
        fan = _fan(w, tuples)
        if fan is None:
            return None
        return (*fan, any(t[2] == t[3] == w for t in tuples))

    def _euler_change(self, root, gone, signatures) -> int:
        """V - E + F after the deletion minus before. Only the rung vertices and the corners
        in ``signatures`` change valence, and twice the number of edges is the sum of the
        valences."""
        old = self.signatures
        d_valence = sum(sig[0] for sig in signatures.values())
        d_valence -= sum(old[v][0] for v in root)
        d_valence -= sum(old[w][0] for w in signatures if w not in root)
        d_vertices = sum(1 for w in signatures if w in root) - len(root)
        return d_vertices - d_valence // 2 - len(gone)

    def _loops_changed(self, old, new) -> bool | None:
        """Whether the boundary loops through the half-edges ``old`` (before) and ``new``
        (after) differ in number; None if the new boundary is not made of loops."""
        overlay = {u: v for u, v in new}
        moved = {u for u, _ in old} | overlay.keys()
        limit = len(self.next_boundary) + len(new) + 1

        def count(edges, step):
            left, loops = set(edges), 0
            while left:
                start, v = left.pop()
                loops += 1
                for _ in range(limit):
                    if v == start:
                        break
                    w = step(v)
                    if w is None:
                        return None
                    left.discard((v, w))
                    v = w
                else:
                    return None
            return loops

        before = count(old, self.next_boundary.get)
        after = count(new, lambda u: overlay.get(u) if u in moved else self.next_boundary.get(u))
        if before is None or after is None:
            return None
        return before != after

    # ------------------------------------------------------------------ changing
    def apply(self, change: Change, wanted=None) -> set[int]:
        """Make the deletion; return the strips whose status may have changed: those with a
        face within two rings of the faces beside the deleted strip (at least those of
        ``wanted``, if given: see :meth:`near`)."""
        self._mesh = None
        self._merge_positions(change)
        for g in change.faces:
            del self.faces[g]
            for t in self.face_strips.pop(g):
                if t != change.strip:
                    self.strip_faces[t].discard(g)
        del self.strip_faces[change.strip]
        self.faces.update(change.mapped)
        for a, b in change.rungs:
            merged = (self.vertex_faces.pop(a) | self.vertex_faces.pop(b)) - change.faces
            del self.signatures[b]
            if a in change.gone:
                del self.signatures[a]
            else:
                self.vertex_faces[a] = merged
        self.signatures.update(change.signatures)
        for u, v in change.old_boundary:
            del self.next_boundary[u]
            del self.prev_boundary[v]
        for u, v in change.new_boundary:
            self.next_boundary[u] = v
            self.prev_boundary[v] = u
        return self.near((a for a, _ in change.rungs), wanted)

    def near(self, vertices, wanted=None) -> set[int]:
        """The strips with a face within two rings of the faces of ``vertices``; given
        ``wanted`` (strips), only those of them are sure to be there, and the rings stop
        growing once they are."""
        faces, around, face_strips = self.faces, self.vertex_faces, self.face_strips
        if wanted is None:
            wanted = self.strip_faces.keys()
        layer = seen = set(vertices)
        ring = {f for v in layer for f in around.get(v, ())}
        found = {t for f in ring for t in face_strips[f]}
        new = ring
        for _ in range(2):  # the next ring: the faces of the corners the last one added
            if found.issuperset(wanted):
                break  # on a small mesh the rings soon meet every strip
            layer = {v for f in new for v in faces[f]} - seen
            seen = seen | layer
            new = {f for v in layer for f in around[v]} - ring
            ring |= new
            found.update(t for f in new for t in face_strips[f])
        return found

    def _merge_positions(self, change: Change) -> None:
        """Place each merged vertex at the mean of its members of highest priority, summed in
        vertex order from -0.0, as ``delete_strips`` does."""
        positions, signatures = self.positions, self.signatures
        for a, b in change.rungs:
            pb = positions.pop(b)
            if a in change.gone:
                del positions[a]
                continue
            ra, rb = _rank(signatures[a]), _rank(signatures[b])
            if ra < rb:
                positions[a] = pb
            elif ra == rb:  # (-0.0 + pa + pb) / 2, bit for bit: -0.0 + p is p
                pa = positions[a]
                positions[a] = [(pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2, (pa[2] + pb[2]) / 2]
