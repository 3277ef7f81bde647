"""Union supermeshes and intersection submeshes of several meshes."""

import pytest

from grammar_evo.algebra import COMMON, distance, intersection, union
from grammar_evo.algebra._search import is_clean
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import grid, pole_disc
from tests import algebra_cases as cases
from tests.meshes import l_shape, plus_shape, relabelled


def _assert_contains_inputs(sm, inputs):
    """Deleting the other inputs' strips gives each input; its distance to the supermesh is
    the number of strips it lacks."""
    for i, m in enumerate(inputs):
        others = [s for s, p in enumerate(sm.provenance) if p is not COMMON and p != i]
        d = delete_strips(sm.mesh, others)
        assert is_clean(sm.mesh, d)
        assert is_isomorphic(d.mesh, m)
        assert distance(sm.mesh, m).distance == sm.mesh.n_strips - m.n_strips == len(others)


@pytest.mark.parametrize(
    "mesh",
    [grid(2, 3), pole_disc(4), l_shape(), plus_shape(), cases.table1_b()[1]],
    ids=["grid", "disc", "L", "plus", "b"],
)
def test_union_of_a_mesh_with_itself_is_itself(mesh):
    u = union([mesh, relabelled(mesh, 5)])
    (sm,) = u.supermeshes
    assert is_isomorphic(sm.mesh, mesh)
    assert sm.provenance == (COMMON,) * mesh.n_strips and sm.dissimilar == ()


@pytest.mark.parametrize(
    ("mesh", "polyedge"),
    [
        (grid(2, 2), (0, 1, 2)),  # along the boundary: a new strip outside
        (grid(2, 2), (1, 4, 7)),  # across the middle: a third column
        (pole_disc(4), (1, 0, 3)),  # through the pole: two new pseudo-quad ends
    ],
    ids=["outside", "middle", "pole"],
)
def test_union_with_the_mesh_plus_one_strip_is_the_mesh_plus_one_strip(mesh, polyedge):
    bigger = add_strip(mesh, polyedge).mesh
    assert bigger.n_strips == mesh.n_strips + 1
    u = union([mesh, bigger])
    assert u.supermeshes
    for sm in u.supermeshes:
        assert is_isomorphic(sm.mesh, bigger)
        assert sorted(p for p in sm.provenance if p is not COMMON) == [1]
        _assert_contains_inputs(sm, [mesh, bigger])


@pytest.mark.slow
def test_fig11_one_submesh_and_five_strip_supermeshes():
    inputs = cases.fig11()
    u = union(inputs)
    (sub,) = u.submeshes
    assert is_isomorphic(sub.mesh, grid(1, 1))
    assert len(sub.records[0]) == 3 and len(sub.records[1]) == 4  # 3 strips; row x column
    assert len(u.supermeshes) == 3 and u.n_failed == 0
    for sm in u.supermeshes:
        assert sm.mesh.n_strips == 5
        assert sorted(sm.provenance, key=str) == [0, 1, 1, None, None]
        _assert_contains_inputs(sm, inputs)


def test_supermeshes_of_the_fig9_pair_contain_both_inputs():
    inputs = cases.fig9()
    u = union(inputs)
    assert len(u.submeshes) == 2 and u.supermeshes
    for sm in u.supermeshes:
        assert sm.mesh.n_strips == 6
        _assert_contains_inputs(sm, inputs)


def test_sources_name_the_deleted_strips_of_each_input():
    inputs = cases.fig11()
    for sm in union(inputs).supermeshes:
        for s, (p, src) in enumerate(zip(sm.provenance, sm.sources, strict=True)):
            if p is COMMON:
                assert src is None
                continue
            i, t = src
            assert i == p and t in sm.records[i].strips
            assert s in sm.dissimilar


def test_three_inputs():
    inputs = [grid(2, 2), grid(3, 2), grid(2, 2, size=(3.0, 1.0))]
    (sub,) = intersection(inputs)
    assert is_isomorphic(sub.mesh, grid(2, 2))
    assert [len(r) for r in sub.records] == [1, 3, 1]  # grid(3, 2): any column goes
    u = union(inputs)
    (sm,) = u.supermeshes
    assert is_isomorphic(sm.mesh, grid(3, 2))
    _assert_contains_inputs(sm, inputs)


def test_intersection_is_iterative_and_keeps_records_for_every_input():
    inputs = [grid(3, 3), grid(2, 4), grid(4, 1)]
    (sub,) = intersection(inputs)
    # grid(3, 3) ∩ grid(2, 4) = grid(2, 3); with grid(4, 1): the 3 × 1 grid
    assert is_isomorphic(sub.mesh, grid(3, 1))
    # 3 × 1 from 3 × 3: keep one of three rows, either way round (6); from 2 × 4: drop one
    # of the two columns and one of the four rows (8); from 4 × 1: drop one column (4)
    assert [len(r) for r in sub.records] == [6, 8, 4]


def test_intersection_of_one_mesh_is_the_mesh():
    (sub,) = intersection([grid(2, 3)])
    assert is_isomorphic(sub.mesh, grid(2, 3)) and sub.records[0][0].strips == frozenset()


def test_no_common_submesh_gives_no_union():
    u = union(cases.table1_c())
    assert u.submeshes == () and u.supermeshes == ()


def test_empty_input_is_refused():
    with pytest.raises(ValueError, match="at least one"):
        union([])
