"""Test meshes of the similarity algebra: the paper's Table 1 / Fig. 9 / Fig. 11 configurations.

The meshes are built as duals of curve arrangements in the unit disc, which makes each one
readable as its list of strips. A coarse quad mesh of a disc is dual to the arrangement of its
strips drawn as curves: every crossing of two curves is a face, every region of the
arrangement is a vertex, and every piece of curve between two crossings crosses the edge
between two faces. The curves are

* ``chord(a, b)``: a straight chord between the points of the unit circle at angles ``a`` and
  ``b`` (degrees): a strip from the boundary to the boundary;
* ``ray(a, pole)``: a segment from the circle at angle ``a`` to the interior point ``pole``: a
  strip ending at a pole; rays ending at the same point end at the same pole, and the regions
  around that point merge into the pole vertex;
* ``loop(centre, radius)``: a circle inside the disc: a closed strip.

The paper's figures are not available here (only its text and tables), so the meshes are not
copies of Fig. 10. Cases (a), (c) and Fig. 11 were designed by hand; (b), (d), (e) and Fig. 9
were found by a random search over arrangements (then rounded to the values below) for pairs
reproducing each column of Table 1, including the paper's number of isomorphism checks (the
number of pairs of clean deletions that Algorithm 1 compares) where the search reached it,
and with poles as in Fig. 10. Each case documents what it matches and where it differs. The
tests re-derive every number with the plain algorithm.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from grammar_evo.mesh.primitives import grid
from grammar_evo.mesh.quadmesh import QuadMesh

Curve = tuple[str, np.ndarray]


def chord(a: float, b: float) -> Curve:
    """A chord of the unit circle between angles ``a`` and ``b`` (degrees)."""
    t = np.radians([a, b])
    return ("open", np.column_stack([np.cos(t), np.sin(t)]))


def ray(a: float, pole: tuple[float, float]) -> Curve:
    """A segment from the unit circle at angle ``a`` (degrees) to the interior point ``pole``."""
    t = np.radians(a)
    return ("open", np.array([[np.cos(t), np.sin(t)], pole], dtype=float))


def loop(centre: tuple[float, float], radius: float, n: int = 48) -> Curve:
    """A circle of ``n`` segments, slightly rotated so no vertex sits on an axis."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False) + 0.0123
    return (
        "closed",
        np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)]),
    )


def _cross(u: np.ndarray, v: np.ndarray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def _crossings(curves: Sequence[Curve]):
    """Proper crossings between segments of different curves: a list of (point, curve a,
    unit tangent a, curve b, unit tangent b), and per curve the (parameter, crossing) list."""
    segments = []
    for ci, (kind, pts) in enumerate(curves):
        n = len(pts)
        for si in range(n if kind == "closed" else n - 1):
            segments.append((ci, si, pts[si], pts[(si + 1) % n]))
    crossings = []
    along: dict[int, list[tuple[float, int]]] = {ci: [] for ci in range(len(curves))}
    for i, (ci, si, p0, p1) in enumerate(segments):
        for cj, sj, q0, q1 in segments[i + 1 :]:
            if ci == cj:
                continue
            r, s = p1 - p0, q1 - q0
            den = _cross(r, s)
            if abs(den) < 1e-12:
                continue
            t, u = _cross(q0 - p0, s) / den, _cross(q0 - p0, r) / den
            if 1e-9 < t < 1 - 1e-9 and 1e-9 < u < 1 - 1e-9:
                x = len(crossings)
                crossings.append((p0 + t * r, ci, r / np.linalg.norm(r), cj, s / np.linalg.norm(s)))
                along[ci].append((si + t, x))
                along[cj].append((sj + u, x))
    return crossings, along


def arrangement_mesh(curves: Sequence[Curve]) -> QuadMesh:
    """Return the quad mesh dual to an arrangement of curves in the unit disc.

    Raises
    ------
    ValueError
        If a curve crosses no other curve (its strip would have no face).
    MeshError
        If the dual is not a valid mesh (e.g. a region touches the circle twice).
    """
    crossings, along = _crossings(curves)
    parent: dict = {}

    def find(a):
        parent.setdefault(a, a)
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def union(a, b) -> None:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb

    def quadrant(c: int, x: int, forward: int, left: bool):
        """The region label beside crossing x, ahead (forward=1) or behind (-1) along curve
        c, on its left or right: (x, sign along curve a, sign along curve b)."""
        _, ca, ua, _cb, ub = crossings[x]
        mine, other = (ua, ub) if c == ca else (ub, ua)
        side = (1 if _cross(mine, other) > 0 else -1) * (1 if left else -1)
        return (x, forward, side) if c == ca else (x, side, forward)

    poles: dict[tuple[float, float], tuple] = {}
    for ci, (kind, pts) in enumerate(curves):
        xs = [x for _, x in sorted(along[ci])]
        if not xs:
            raise ValueError(f"curve {ci} crosses no other curve")
        steps = list(zip(xs, xs[1:], strict=False))
        if kind == "closed":
            steps.append((xs[-1], xs[0]))
        for x1, x2 in steps:
            for left in (True, False):
                union(quadrant(ci, x1, 1, left), quadrant(ci, x2, -1, left))
        if kind == "open":
            for end, x, forward in ((pts[0], xs[0], -1), (pts[-1], xs[-1], 1)):
                if abs(np.hypot(*end) - 1.0) > 1e-9:
                    # an interior end: both sides beyond the last crossing are the pole
                    a, b = quadrant(ci, x, forward, True), quadrant(ci, x, forward, False)
                    union(a, b)
                    union(a, poles.setdefault((round(end[0], 9), round(end[1], 9)), a))
    index: dict = {}
    samples: list[list[np.ndarray]] = []
    faces = []
    for x, (pt, _ca, ua, _cb, ub) in enumerate(crossings):
        corners = []
        for sa in (1, -1):
            for sb in (1, -1):
                d = sa * ua + sb * ub
                corners.append((np.arctan2(d[1], d[0]), (x, sa, sb), pt + 0.2 * d))
        corners.sort(key=lambda c: c[0])  # counter-clockwise around the crossing
        face = []
        for _, label, p in corners:
            root = find(label)
            if root not in index:
                index[root] = len(index)
                samples.append([])
            samples[index[root]].append(p)
            face.append(index[root])
        faces.append(face)
    return QuadMesh([np.mean(s, axis=0) for s in samples], faces)


# ---------------------------------------------------------------------------------------------
# Table 1 of the paper: (n1, n2, n0, k, d, # submeshes), # isomorphism checks, time [s].
# "# submeshes" in the paper counts the pairs of deletions that give isomorphic meshes: at
# k = 0 every submesh is isomorphic to the smaller input, so the 15 of Fig. 10(a) cannot be 15
# isomorphism classes. ``DistanceResult.n_matches`` is that count; ``len(submeshes)`` counts
# the classes. The checks are the pairs of clean deletions compared
# (``DistanceResult.n_candidate_pairs``, the plain search's ``n_checks``).
PAPER_TABLE1 = {
    "a": dict(n1=8, n2=4, n0=4, k=0, d=4, submeshes=15, checks=55, time=0.58),
    "b": dict(n1=10, n2=8, n0=8, k=0, d=2, submeshes=1, checks=41, time=0.52),
    "c": dict(n1=4, n2=2, n0=None, k=2, d=4, submeshes=0, checks=5, time=0.025),
    "d": dict(n1=6, n2=5, n0=4, k=1, d=3, submeshes=1, checks=62, time=0.30),
    "e": dict(n1=8, n2=6, n0=3, k=3, d=8, submeshes=2, checks=1516, time=12.4),
}
# what the meshes below reach where they differ from the paper
OURS_CHECKS = {"e": 933}


def _vertical(x: float) -> Curve:
    """The vertical chord of the unit circle at abscissa ``x``."""
    a = float(np.degrees(np.arccos(x)))
    return chord(-a, a)


def table1_a() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 10(a), several submeshes: six parallel strips and two strips ending at a pole,
    against two parallel strips and the same two.

    M1: six vertical chords crossed by two rays from the left that end at one pole on the
    right: a 6 × 2 grid whose right side has collapsed into the pole (the last two faces are
    pseudo-quads). M2: the same with two vertical chords. Deleting any 4 of the 6 verticals
    gives M2: C(6, 4) = 15 matches at k = 0, one class. The other clean 4-deletions are 3
    verticals and 1 of the 2 rays (C(6, 3) · 2 = 40); deleting both rays leaves chords that
    cross nothing: 15 + 40 = 55 pairs compared, the paper's 55. A plain 6 × 2 grid against a
    2 × 2 grid gives the same numbers without a pole.
    """
    pole = (0.8, 0.0)
    rays = [ray(170, pole), ray(190, pole)]
    xs = (-0.6, -0.4, -0.2, 0.0, 0.2, 0.4)
    return (
        arrangement_mesh([*map(_vertical, xs), *rays]),
        arrangement_mesh([*map(_vertical, xs[:2]), *rays]),
    )


def table1_b() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 10(b), a single submesh: the smaller mesh is the larger one without two strips,
    and only one pair of strips of the larger mesh gives it.

    M1: a pole with four rays and six chords (10 strips); M2 drops the ray at -89.1° and the
    chord (-158.6°, -29.5°) (8 strips). 41 of the 45 pairs of strips of M1 are clean
    deletions, the paper's 41 checks; both meshes have a pole, as in Fig. 10.
    """
    pole = (-0.171, 0.393)
    rays = [ray(175.6, pole), ray(174.0, pole), ray(-12.7, pole)]
    chords = [
        chord(-6.2, 141.8),
        chord(-41.2, -177.5),
        chord(-30.2, 109.1),
        chord(150.0, -66.6),
        chord(-62.3, -115.4),
    ]
    m1 = arrangement_mesh([*rays, ray(-89.1, pole), chord(-158.6, -29.5), *chords])
    return m1, arrangement_mesh([*rays, *chords])


def table1_c() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 10(c), no submesh: four chords around a valence-3 singularity against a single
    pseudo-quad.

    Chords A, B cross at the centre, C crosses both near it (a triangle: the interior
    valence-3 vertex) and D crosses both farther out (5 faces, 4 strips). Every clean
    2-deletion of M1 leaves one quad (5 of the 6 pairs; deleting A and B deletes every face),
    never a pseudo-quad, and deleting a strip of the pseudo-quad leaves nothing: no submesh,
    d = 4 + 2 - 2 = 4, and 5 pairs compared, the paper's 5. Poles: M2's only.
    """
    m1 = arrangement_mesh([chord(200, 20), chord(160, -20), chord(-72.5, 72.5), chord(-53.1, 53.1)])
    return m1, arrangement_mesh([ray(0, (0.0, 0.0)), chord(80, -80)])


def table1_d() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 10(d), k = 1: two meshes with a pole and a closed strip sharing four strips.

    M1: two rays into a pole, a loop and three chords; M2: one of the rays, the loop, two of
    the chords and another chord. The only common 4-strip structure is the shared ray, loop
    and two chords (one pair of deletions); 62 pairs compared, the paper's 62.
    """
    pole = (0.369, 0.265)
    shared_loop = loop((-0.042, 0.088), 0.665)
    m1 = arrangement_mesh(
        [
            ray(-109.1, pole),
            ray(-155.0, pole),
            shared_loop,
            chord(-47.5, -160.8),
            chord(61.8, -154.7),
            chord(-136.4, 56.6),
        ]
    )
    m2 = arrangement_mesh(
        [
            ray(-155.0, pole),
            shared_loop,
            chord(-47.5, -160.8),
            chord(-162.9, 77.9),
            chord(61.8, -154.7),
        ]
    )
    return m1, m2


def table1_e() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 10(e), a large distance: two different meshes sharing only 3-strip submeshes.

    M1: six chords and two rays, each ending at a pole of its own (8 strips); M2: two rays
    into one pole, two loops and two chords (6 strips). At k = 3 two non-isomorphic 3-strip
    submeshes are found, each by exactly one pair of deletions (so 2 whichever way the paper
    counted), d = 8 + 6 - 2 * 3 = 8; both inputs have poles. Differs from the paper: the
    plain search compares 933 pairs of clean deletions, not 1516 (these meshes have fewer
    clean deletions than the paper's).
    """
    m1 = arrangement_mesh(
        [
            chord(24.5, -169.2),
            chord(-153.6, 80.7),
            chord(-161.9, 46.7),
            chord(17.0, 169.3),
            chord(-81.2, 88.8),
            chord(50.3, -77.7),
            ray(-128.7, (0.447, -0.180)),
            ray(146.6, (0.488, 0.336)),
        ]
    )
    pole = (0.073, -0.529)
    m2 = arrangement_mesh(
        [
            ray(177.7, pole),
            ray(-161.7, pole),
            loop((-0.264, -0.038), 0.577),
            loop((0.037, -0.062), 0.294),
            chord(-27.1, -177.5),
            chord(-34.7, -152.0),
        ]
    )
    return m1, m2


def fig9() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 9: two 5-strip meshes with two non-isomorphic 4-strip submeshes (d = 2).

    Both share a ray into a pole and three chords; M1 adds a second ray into the pole, M2 a
    fourth chord. Deleting the extra strip of each gives the shared structure; deleting
    another strip of each (found by the search, see the tests) gives a second, different
    4-strip submesh.
    """
    pole = (-0.038, 0.498)
    shared = [ray(-142.0, pole), chord(-133.1, 8.5), chord(-86.1, -38.7), chord(160.9, -55.0)]
    return (
        arrangement_mesh([ray(-54.3, pole), *shared]),
        arrangement_mesh([*shared, chord(171.7, -112.5)]),
    )


def fig11() -> tuple[QuadMesh, QuadMesh]:
    """Fig. 11: inputs with 3 and 4 strips and one 2-strip submesh.

    M1: three chords crossing pairwise, three quads around an interior valence-3 vertex;
    M2: the 2 × 2 grid. Deleting one strip of M1 or a row and a column of M2 leaves one quad;
    no 3-strip submesh is shared (M2 minus a strip is a 2 × 1 grid, not M1), so d = 3. The
    paper's figure (not available here) has other meshes; this pair gives, like it, one
    submesh, three 5-strip supermeshes and three intermediary meshes with 3 and 4 strips.
    """
    return arrangement_mesh([chord(0, 160), chord(120, 280), chord(240, 40)]), grid(2, 2)


def triangle_counterexample() -> tuple[QuadMesh, QuadMesh, QuadMesh]:
    """Three 5-strip meshes on which Algorithm 1 breaks the triangle inequality.

    Found by the property tests (random arrangements and rules), kept as explicit faces.
    d(A, B) = 2 (a common 4-strip submesh), d(A, C) = 4 (a common 3-strip submesh), but B and
    C share no submesh at all, even allowing deletions whose strip count changes (only
    collateral deletions and changed boundaries excluded): d(B, C) = 5 + 5 - 2 = 8 > 2 + 4.
    Going B → A → C takes at most 6 rules, but through additions first; Algorithm 1 only
    looks for paths that delete first and add after (a common submesh), so its distance is
    not a metric in general, contrary to the paper's section 2.2.1.
    """
    a = QuadMesh(
        [
            (1.138, -0.097),
            (1.333, -0.108),
            (1.026, 0.149),
            (0.536, 0.297),
            (0.79, -0.024),
            (0.64, 0.161),
            (0.274, 0.133),
            (0.261, 0.463),
            (0.248, 0.215),
        ],
        [(0, 1, 2, 3), (4, 0, 3, 5), (6, 5, 3, 7), (6, 7, 3, 8), (8, 4, 6, 6), (4, 5, 6, 6)],
    )
    b = QuadMesh(
        [
            (1.138, -0.097),
            (1.333, -0.108),
            (1.18, 0.021),
            (0.975, 0.017),
            (1.026, 0.149),
            (0.536, 0.297),
            (0.489, 0.119),
            (0.735, 0.013),
            (0.64, 0.161),
            (0.274, 0.135),
            (0.261, 0.463),
        ],
        [
            (0, 1, 2, 3),
            (3, 2, 4, 5),
            (6, 0, 3, 7),
            (7, 3, 5, 8),
            (9, 8, 5, 10),
            (9, 10, 5, 6),
            (6, 7, 9, 9),
            (7, 8, 9, 9),
        ],
    )
    c = QuadMesh(
        [
            (0.755, 0.128),
            (1.27, -0.175),
            (0.964, 0.082),
            (0.374, 0.402),
            (0.272, 0.133),
            (0.255, 0.466),
            (0.243, 0.215),
            (0.7, 0.0),
        ],
        [(0, 1, 2, 3), (4, 0, 3, 5), (4, 5, 3, 6), (6, 7, 4, 4), (7, 0, 4, 4)],
    )
    return a, b, c
