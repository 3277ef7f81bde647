"""Fans of the vertices around a strip, as the working mesh of density reduction reads them.

:class:`grammar_evo.grammar._density_patch.WorkingMesh` judges a strip deletion by the faces
around the strip with their corners merged: :func:`_merge_faces` merges them in one pass and
gathers, for each merged vertex, its fan (the corner before it in each face → the corner
after); :func:`_fan_shape` tells whether such a fan is one fan and gives the vertex's valence
and whether it is on the boundary; :func:`_fan` does both for one vertex amid given faces.
"""

from __future__ import annotations


def _fan(w: int, faces) -> tuple[int, bool] | None:
    """``(valence, on boundary)`` of ``w`` amid ``faces`` (tuples, each with ``w`` once), or
    None when they are not one fan around it."""
    after = {}  # corner before w in a face -> the corner after it
    for a, b, c, d in faces:  # w's neighbours in the face's cycle, (a, b, p) if c == d
        if w == a:
            before, nxt = c if c == d else d, b
        elif w == b:
            before, nxt = a, c
        elif w == c:
            before, nxt = b, a if c == d else d
        else:
            before, nxt = c, a
        if before in after:
            return None
        after[before] = nxt
    return _fan_shape(after)


def _fan_shape(after: dict[int, int]) -> tuple[int, bool] | None:
    """``(valence, on boundary)`` of a vertex whose faces go from the corner before it to
    the corner after it as in ``after``, or None when they are not one fan."""
    n = len(after)
    starts = after.keys() - set(after.values())
    if len(starts) > 1:
        return None
    first = next(iter(starts)) if starts else next(iter(after))
    v, steps = after[first], 1
    while v in after and v != first and steps <= n:
        v, steps = after[v], steps + 1
    if steps != n:
        return None
    return (n + 1, True) if starts else (n, False)


def _merge_faces(faces, root: dict[int, int], around: set[int]):
    """The faces ``around`` the rungs, their corners merged as in ``root`` (a rung vertex →
    its class), in one pass.

    Returns None when a face loses a corner (the strip is not simple), else ``(mapped,
    runs, fans, poles)``: each face → its merged corners; the directed edges run by them
    (None if one is run twice: no valid mesh); each class → its fan as {corner before it
    in a face: corner after}; the vertices at the doubled corner of a pseudo-quad. A class
    that meets a corner before it twice runs that edge twice, so its fan is then moot.
    """
    get = root.get
    mapped = {}
    runs: set[tuple[int, int]] = set()
    n_runs = 0
    fans: dict[int, dict[int, int]] = {}
    poles = set()
    for f in around:
        a, b, c, d = faces[f]
        A, B, C, D = get(a, a), get(b, b), get(c, c), get(d, d)
        if c == d:
            if A == B or B == C or C == A:
                return None
            mapped[f] = (A, B, C, D)
            poles.add(C)
            n_runs += 3
            runs.update(((C, A), (A, B), (B, C)))
            corners = ((a, C, A, B), (b, A, B, C), (c, B, C, A))
        else:
            if len({A, B, C, D}) != 4:
                return None
            mapped[f] = (A, B, C, D)
            n_runs += 4
            runs.update(((D, A), (A, B), (B, C), (C, D)))
            corners = ((a, D, A, B), (b, A, B, C), (c, B, C, D), (d, C, D, A))
        for v, before, w, after in corners:
            if v in root:
                fan = fans.get(w)
                if fan is None:
                    fans[w] = {before: after}
                else:
                    fan[before] = after
    return mapped, runs if len(runs) == n_runs else None, fans, poles
