"""Metric properties of the distance on random meshes built from strip rules (Figs. 7-8)."""

from itertools import combinations

import networkx as nx
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar_evo.algebra import COMMON, distance, intersection, union
from grammar_evo.algebra._search import is_clean
from grammar_evo.errors import MeshError
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import is_isomorphic, mesh_graph
from grammar_evo.mesh.polyedges import polyedge_defect
from tests import algebra_cases as cases
from tests.meshes import relabelled

SETTINGS = dict(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
angles = st.floats(0, 360, allow_nan=False).map(lambda a: round(a, 1))


@st.composite
def arrangements(draw, max_strips: int = 6):
    """A disc mesh dual to random chords, rays into one pole and maybe a loop."""
    curves = [
        cases.chord(a, a + draw(st.floats(100, 260).map(lambda x: round(x, 1))))
        for a in draw(st.lists(angles, min_size=2, max_size=4))
    ]
    n_rays = draw(st.integers(0, 2))
    if n_rays:
        pole = (draw(st.floats(-0.4, 0.4)), draw(st.floats(-0.4, 0.4)))
        curves += [
            cases.ray(a, pole) for a in draw(st.lists(angles, min_size=n_rays, max_size=n_rays))
        ]
    if draw(st.booleans()):
        curves.append(cases.loop((draw(st.floats(-0.2, 0.2)), 0.0), draw(st.floats(0.2, 0.6))))
    try:
        mesh = cases.arrangement_mesh(curves[:max_strips])
    except (MeshError, ValueError):
        assume(False)
    assume(mesh.n_boundaries == 1 and 3 <= mesh.n_strips <= max_strips)
    return mesh


def _random_polyedge(draw, mesh):
    """A shortest edge path between two boundary vertices, valid for an addition, or None."""
    bnd = sorted(mesh.boundary_vertices)
    a, b = draw(st.sampled_from(bnd)), draw(st.sampled_from(bnd))
    if a == b:
        return None
    path = tuple(nx.shortest_path(mesh_graph(mesh), a, b))
    return path if polyedge_defect(mesh, path) is None else None


@st.composite
def ruled(draw, max_strips: int = 6):
    """A random arrangement after a few random clean deletions and additions."""
    mesh = draw(arrangements(max_strips))
    for _ in range(draw(st.integers(0, 2))):
        if draw(st.booleans()) and mesh.n_strips > 3:
            d = delete_strips(mesh, [draw(st.integers(0, mesh.n_strips - 1))])
            if is_clean(mesh, d):
                mesh = d.mesh
        elif mesh.n_strips < max_strips:
            pe = _random_polyedge(draw, mesh)
            if pe is not None:
                mesh = add_strip(mesh, pe).mesh
    return mesh


@pytest.mark.slow
@settings(**SETTINGS)
@given(ruled(), st.integers(0, 10**6))
def test_distance_to_itself_is_zero(mesh, seed):
    r = distance(mesh, relabelled(mesh, seed))
    assert (r.distance, r.n0) == (0, mesh.n_strips)


@pytest.mark.slow
@settings(**SETTINGS)
@given(ruled(), ruled())
def test_zero_iff_isomorphic_and_symmetric(a, b):
    ab, ba = distance(a, b), distance(b, a)
    assert (ab.distance == 0) == is_isomorphic(a, b)
    assert (ab.distance, ab.n0, ab.k, len(ab.submeshes)) == (
        ba.distance,
        ba.n0,
        ba.k,
        len(ba.submeshes),
    )
    assert ab.n_matches == ba.n_matches


@pytest.mark.slow
@settings(**SETTINGS)
@given(ruled(), ruled())
def test_distance_from_the_submesh_size(a, b):
    r = distance(a, b)
    if r.submeshes:
        assert r.distance == a.n_strips + b.n_strips - 2 * r.n0
        assert all(s.mesh.n_strips == r.n0 for s in r.submeshes)
    else:
        assert r.distance == a.n_strips + b.n_strips - 2
    assert (r.distance - abs(a.n_strips - b.n_strips)) % 2 == 0


@pytest.mark.slow
@settings(**SETTINGS)
@given(ruled(6), st.data())
def test_triangle_inequality_through_submeshes(mesh, data):
    # B and C are clean deletions of A, and C of B: the paper's equality case (eq. 4)
    n = mesh.n_strips
    s1 = data.draw(st.sets(st.integers(0, n - 1), max_size=max(0, n - 3)))
    d1 = delete_strips(mesh, s1)
    assume(is_clean(mesh, d1))
    b = d1.mesh
    s2 = data.draw(st.sets(st.integers(0, b.n_strips - 1), max_size=max(0, b.n_strips - 2)))
    d2 = delete_strips(b, s2)
    assume(is_clean(b, d2))
    c = d2.mesh
    ab, bc, ac = (distance(x, y).distance for x, y in ((mesh, b), (b, c), (mesh, c)))
    assert ac <= ab + bc and ab <= ac + bc and bc <= ab + ac


def test_triangle_inequality_fails_on_a_counterexample():
    # a known limitation of Algorithm 1 (see the case's docstring): not a metric in general
    a, b, c = cases.triangle_counterexample()
    ab, ac, bc = (distance(x, y, fast=False) for x, y in ((a, b), (a, c), (b, c)))
    assert (ab.distance, ab.n0) == (2, 4)
    assert (ac.distance, ac.n0) == (4, 3)
    assert (bc.distance, bc.submeshes) == (8, ())
    assert bc.distance > ab.distance + ac.distance


@pytest.mark.slow
@settings(**SETTINGS)
@given(ruled(), ruled())
def test_fast_and_plain_give_the_same_answer(a, b):
    f, p = distance(a, b), distance(a, b, fast=False)
    assert (f.distance, f.k, f.n0) == (p.distance, p.k, p.n0)
    assert f.n_candidate_pairs >= p.n_candidate_pairs == p.n_checks
    assert len(f.submeshes) == len(p.submeshes)
    for sf, sp in zip(f.submeshes, p.submeshes, strict=True):
        assert [[r.strips for r in rs] for rs in sf.records] == [
            [r.strips for r in rs] for rs in sp.records
        ]
        assert [[r.polyedges for r in rs] for rs in sf.records] == [
            [r.polyedges for r in rs] for rs in sp.records
        ]
    assert f.n_checks <= p.n_checks + (a.n_strips + b.n_strips) ** 2


def _brute_force_distance(a, b):
    """Largest common clean deletion result over all sizes at once, by VF2."""

    def results(m):
        out = []
        for size in range(m.n_strips - 1):
            for s in combinations(range(m.n_strips), size):
                d = delete_strips(m, s)
                if is_clean(m, d):
                    out.append(d.mesh)
        return out

    ra, rb = results(a), results(b)
    n0 = max(
        (x.n_strips for x in ra for y in rb if x.n_strips == y.n_strips and is_isomorphic(x, y)),
        default=1,
    )
    return a.n_strips + b.n_strips - 2 * n0


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 20})
@given(ruled(5), ruled(5))
def test_against_a_brute_force_search(a, b):
    assert distance(a, b).distance == _brute_force_distance(a, b)


@pytest.mark.slow
@settings(**SETTINGS)
@given(ruled(), st.data())
def test_j_clean_deletions_give_distance_j(mesh, data):
    j = data.draw(st.integers(1, max(1, mesh.n_strips - 2)))
    strips = data.draw(st.sets(st.integers(0, mesh.n_strips - 1), min_size=j, max_size=j))
    d = delete_strips(mesh, strips)
    assume(is_clean(mesh, d))
    assert distance(mesh, d.mesh).distance == j


@pytest.mark.slow
@settings(**SETTINGS)
@given(arrangements(5), st.data())
def test_j_additions_give_distance_j(mesh, data):
    current, crossings = mesh, []
    for _ in range(data.draw(st.integers(1, 2))):
        pe = _random_polyedge(data.draw, current)
        assume(pe is not None)
        step = add_strip(current, pe)
        assume(step.mesh.n_strips == current.n_strips + 1)
        crossings.append(step.crossing)  # old faces keep their indices through additions
        current = step.mesh
    added = {current.strips.face_strips[f][d] for f, d in crossings}
    # the added strips are independent rules when deleting them all gives the mesh back
    back = delete_strips(current, added)
    assume(is_clean(current, back) and is_isomorphic(back.mesh, mesh))
    assert distance(mesh, current).distance == current.n_strips - mesh.n_strips


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 15})
@given(ruled(5), ruled(5), ruled(5))
def test_intersection_records_reach_the_submesh_from_every_input(a, b, c):
    for sub in intersection([a, b, c]):
        for m, records in zip((a, b, c), sub.records, strict=True):
            assert records
            for rec in records:
                assert is_clean(m, rec.deletion) and is_isomorphic(rec.mesh, sub.mesh)


@pytest.mark.slow
@settings(**{**SETTINGS, "max_examples": 15})
@given(ruled(5), ruled(5))
def test_every_supermesh_contains_each_input(a, b):
    for sm in union([a, b], max_orders=6).supermeshes:
        for i, m in enumerate((a, b)):
            others = [s for s, p in enumerate(sm.provenance) if p is not COMMON and p != i]
            d = delete_strips(sm.mesh, others)
            assert is_clean(sm.mesh, d) and is_isomorphic(d.mesh, m)
            assert distance(sm.mesh, m).distance == len(others)
