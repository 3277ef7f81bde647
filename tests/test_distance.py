"""Topological distance (Algorithm 1): the paper's Table 1, Figs. 7-9, records and polyedges."""

import itertools
import time
from types import SimpleNamespace

import pytest

from grammar_evo.algebra import distance
from grammar_evo.algebra._search import clear_cache, is_clean
from grammar_evo.errors import GrammarEvoError, SearchLimitError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from tests import algebra_cases as cases
from tests.meshes import l_shape, relabelled


def _pole_rings(k: int, rings: int) -> QuadMesh:
    """A pole with ``k`` rays (pseudo-quads) and ``rings`` rings of quads around it."""
    curves = [cases.ray(360 * i / k + 7, (0.0, 0.0)) for i in range(k)]
    curves += [cases.loop((0.0, 0.0), 0.25 + 0.6 * r / max(rings, 1)) for r in range(rings)]
    return cases.arrangement_mesh(curves)


def _same_answer(fast, plain):
    assert (fast.distance, fast.k, fast.n0, fast.n1, fast.n2) == (
        plain.distance,
        plain.k,
        plain.n0,
        plain.n1,
        plain.n2,
    )
    # the fast search counts previewed pairs, a superset of the clean pairs plain compares
    assert fast.n_candidate_pairs >= plain.n_candidate_pairs == plain.n_checks
    assert len(fast.submeshes) == len(plain.submeshes)
    for f, p in zip(fast.submeshes, plain.submeshes, strict=True):
        assert f.mesh.faces == p.mesh.faces
        for rf, rp in zip(f.records, p.records, strict=True):
            assert [r.strips for r in rf] == [r.strips for r in rp]
            assert [r.polyedges for r in rf] == [r.polyedges for r in rp]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(cases.PAPER_TABLE1))
def test_table1_configuration_with_the_plain_algorithm(name):
    m1, m2 = getattr(cases, f"table1_{name}")()
    paper = cases.PAPER_TABLE1[name]
    plain = distance(m1, m2, fast=False)
    assert (plain.n1, plain.n2, plain.n0, plain.k, plain.distance) == (
        paper["n1"],
        paper["n2"],
        paper["n0"],
        paper["k"],
        paper["d"],
    )
    assert plain.n_matches == paper["submeshes"]
    assert plain.n_checks == cases.OURS_CHECKS.get(name, paper["checks"])
    _same_answer(distance(m1, m2), plain)


def test_table1_a_has_one_class_reached_fifteen_ways():
    m1, m2 = cases.table1_a()
    assert len(m1.poles) == len(m2.poles) == 1
    (sub,) = distance(m1, m2).submeshes
    assert is_isomorphic(sub.mesh, m2)
    assert len(sub.records[0]) == 15 and len(sub.records[1]) == 1
    # each way deletes four of the six verticals (strips of two faces), never a ray
    for rec in sub.records[0]:
        assert all(len(m1.strips[s].faces) == 2 for s in rec.strips)


def test_grid_version_of_table1_a():
    r = distance(grid(6, 2), grid(2, 2), fast=False)
    assert (r.n0, r.k, r.distance, r.n_matches, r.n_checks) == (4, 0, 4, 15, 55)


def test_table1_b_submesh_is_the_smaller_mesh():
    m1, m2 = cases.table1_b()
    (sub,) = distance(m1, m2).submeshes
    assert is_isomorphic(sub.mesh, m2)
    assert sub.records[1][0].strips == frozenset()


def test_table1_d_submesh_is_the_shared_structure():
    m1, m2 = cases.table1_d()
    pole = (0.369, 0.265)
    shared = cases.arrangement_mesh(
        [
            cases.ray(-155.0, pole),
            cases.loop((-0.042, 0.088), 0.665),
            cases.chord(-47.5, -160.8),
            cases.chord(61.8, -154.7),
        ]
    )
    (sub,) = distance(m1, m2).submeshes
    assert is_isomorphic(sub.mesh, shared)


def test_table1_e_two_classes_each_reached_once():
    m1, m2 = cases.table1_e()
    r = distance(m1, m2)
    assert len(r.submeshes) == 2 == r.n_matches
    assert not is_isomorphic(r.submeshes[0].mesh, r.submeshes[1].mesh)
    assert m1.poles and m2.poles


def test_fig9_two_non_isomorphic_submeshes():
    m1, m2 = cases.fig9()
    r = distance(m1, m2, fast=False)
    assert (r.n1, r.n2, r.n0, r.k, r.distance) == (5, 5, 4, 1, 2)
    assert len(r.submeshes) == 2
    assert not is_isomorphic(r.submeshes[0].mesh, r.submeshes[1].mesh)
    _same_answer(distance(m1, m2), r)


@pytest.mark.parametrize(
    ("a", "b"),
    [
        (grid(3, 3), grid(2, 2)),
        (grid(4, 2), grid(2, 3)),
        (pole_disc(6), pole_disc(4)),
        (annulus(6, 2), annulus(4, 1)),
        (l_shape(), grid(2, 2)),
    ],
    ids=["grids", "grids2", "discs", "annuli", "L-grid"],
)
def test_symmetric_meshes_fast_and_plain_agree(a, b):
    # the fast search builds one deletion per orbit of the symmetries: the records found
    # by symmetry must be exactly the plain search's
    _same_answer(distance(a, b), distance(a, b, fast=False))


def test_grid_records_by_hand():
    # 3 x 3 to 2 x 2: one of three rows and one of three columns: 9 ways, one class
    r = distance(grid(3, 3), grid(2, 2))
    (sub,) = r.submeshes
    assert (r.distance, r.k, len(sub.records[0]), len(sub.records[1])) == (2, 0, 9, 1)


def test_fig7_two_deletions_and_two_additions_give_four():
    # pole_disc(5) -> delete 2 rays -> pole_disc(3) -> add 2 rings -> 3 rays, 3 rings.
    # The 5-strip submeshes of the first are pole discs with 4 rays (deleting the ring
    # collapses everything); those of the second have a pole of 3 rays (deleting a ring) or
    # 2 rays: never 4, so the largest common submesh is pole_disc(3): d = 6 + 6 - 2 * 4.
    a, b = pole_disc(5), _pole_rings(3, 3)
    assert a.n_strips == b.n_strips == 6
    r = distance(a, b)
    assert (r.distance, r.n0, r.k) == (4, 4, 2)
    assert all(is_isomorphic(s.mesh, pole_disc(3)) for s in r.submeshes)


def test_fig8_deletion_with_a_collateral_deletion_counts_two():
    m = l_shape()
    horizontal = next(
        i for i, s in enumerate(m.strips) if len(s.faces) == 2 and set(s.faces) == {0, 1}
    )
    d = delete_strips(m, [horizontal])
    assert len(d.collateral) == 1 and not is_clean(m, d)
    assert distance(m, d.mesh).distance == 2


@pytest.mark.parametrize(
    "mesh",
    [grid(3, 2), pole_disc(5), annulus(4, 2), l_shape()],
    ids=["grid", "disc", "annulus", "L"],
)
def test_distance_to_a_relabelled_copy_is_zero(mesh):
    r = distance(mesh, relabelled(mesh, 3))
    assert (r.distance, r.k, r.n0) == (0, 0, mesh.n_strips)


def test_records_are_clean_deletions_onto_isomorphic_copies():
    m1, m2 = cases.table1_d()
    r = distance(m1, m2)
    for sub in r.submeshes:
        for mesh, records in zip((m1, m2), sub.records, strict=True):
            for rec in records:
                assert is_clean(mesh, delete_strips(mesh, rec.strips))
                assert is_isomorphic(rec.mesh, sub.mesh)
                assert len(rec.strips) == mesh.n_strips - r.n0
                assert set(rec.polyedges) == set(rec.strips)


def test_polyedges_are_edge_paths_of_the_copy():
    m1, m2 = cases.table1_b()
    for sub in distance(m1, m2).submeshes:
        for records in sub.records:
            for rec in records:
                edges = set(rec.mesh.edges)
                for path in rec.polyedges.values():
                    steps = [(u, v) for u, v in zip(path, path[1:], strict=False) if u != v]
                    assert all((min(e), max(e)) in edges for e in steps)


def test_symmetric_call_order_swaps_the_records():
    m1, m2 = cases.table1_d()
    ab, ba = distance(m1, m2), distance(m2, m1)
    assert (ab.distance, ab.n0, ab.k) == (ba.distance, ba.n0, ba.k)
    assert (ab.n1, ab.n2) == (ba.n2, ba.n1)
    assert [[r.strips for r in s.records[0]] for s in ab.submeshes] == sorted(
        [[r.strips for r in s.records[1]] for s in ba.submeshes],
        key=lambda rs: [sorted(x) for x in rs],
    )


def test_different_numbers_of_boundaries_are_refused():
    with pytest.raises(ValueError, match="boundaries"):
        distance(grid(2, 2), annulus(4))


def test_non_mesh_is_refused():
    with pytest.raises(TypeError, match="input 1"):
        distance(grid(2, 2), "grid")


# ---------------------------------------------------------------------- limits and progress


def _cold_distance(a, b, **kw):
    clear_cache()  # memoised previews from earlier tests would cost no work
    return distance(a, b, **kw)


@pytest.mark.slow
@pytest.mark.parametrize("fast", [True, False])
def test_work_limit_stops_with_the_bounds_found_so_far(fast):
    # 10(e): n1 = 8, n2 = 6, no submesh below k = 3, so a search stopped during level 2 knows
    # the distance is at least 8 - 6 + 2 * 2 = 6 and at most 8 + 6 - 2 = 12 (it is 8)
    m1, m2 = cases.table1_e()
    starts = {}
    _cold_distance(m1, m2, fast=fast, progress=lambda p: starts.setdefault(p.level, p.nodes))
    limit = starts[2] + 1
    with pytest.raises(SearchLimitError, match="max_nodes") as caught:
        _cold_distance(m1, m2, fast=fast, max_nodes=limit)
    err = caught.value
    assert (err.level, err.lower_bound, err.upper_bound, err.nodes) == (2, 6, 12, limit)
    assert isinstance(err, GrammarEvoError)


def test_large_grids_stop_at_a_time_limit(monkeypatch):
    # the measured case of issue #13: 10 × 10 against 3 × 7 grids, 20 and 10 strips; at
    # level 0 the distance is known to be at least 20 - 10 and at most 20 + 10 - 2. The search's
    # clock advances 1 ms per reading (one per node), so the limit falls after at least 200
    # nodes whatever the machine's speed, long before level 0's thousands of nodes are done
    import grammar_evo.algebra._budget as budget

    start = time.monotonic()
    readings = itertools.count()
    monkeypatch.setattr(
        budget, "time", SimpleNamespace(monotonic=lambda: start + 1e-3 * next(readings))
    )
    with pytest.raises(SearchLimitError, match="max_seconds") as caught:
        _cold_distance(grid(10, 10), grid(3, 7), max_seconds=0.2)
    err = caught.value
    assert (err.level, err.lower_bound, err.upper_bound) == (0, 10, 28)
    assert 0.2 <= err.seconds < 0.21 and err.nodes >= 199


def test_progress_reports_levels_and_counts():
    m1, m2 = cases.table1_d()  # k = 1: levels 0 and 1 are searched
    seen = []
    result = _cold_distance(m1, m2, progress=seen.append, progress_every=5)
    assert sorted({p.level for p in seen}) == [0, 1]
    assert all(p.n_levels == 5 and p.upper_bound == 9 for p in seen)
    assert [p.lower_bound for p in seen if p.level == 1][0] == 3
    counts = [p.nodes for p in seen]
    assert counts == sorted(counts) and counts[0] == 0
    assert any(p.nodes and p.nodes % 5 == 0 for p in seen)
    assert result.distance == 3


@pytest.mark.parametrize("name", sorted(cases.PAPER_TABLE1))
def test_generous_limits_change_nothing(name):
    m1, m2 = getattr(cases, f"table1_{name}")()
    plain = distance(m1, m2)
    limited = _cold_distance(m1, m2, max_nodes=10**7, max_seconds=3600, progress=lambda p: None)
    assert (limited.distance, limited.k, limited.n0, limited.n_checks) == (
        plain.distance,
        plain.k,
        plain.n0,
        plain.n_checks,
    )
    assert [s.mesh.faces for s in limited.submeshes] == [s.mesh.faces for s in plain.submeshes]


def test_negative_limits_are_refused():
    with pytest.raises(ValueError, match="max_nodes"):
        distance(grid(2, 2), grid(1, 1), max_nodes=-1)
    with pytest.raises(ValueError, match="max_seconds"):
        distance(grid(2, 2), grid(1, 1), max_seconds=-1.0)
