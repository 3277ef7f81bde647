"""Intermediary meshes and the hybrid family (Fig. 11, eqs. 10 and 14)."""

from itertools import combinations

import pytest

from grammar_evo.algebra import COMMON, distance, hybrids, intermediary, union
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import grid
from tests import algebra_cases as cases


def test_intermediary_of_a_grid_by_hand():
    g = grid(3, 3)
    columns = [
        s
        for s, st in enumerate(g.strips)
        if st.faces == tuple(sorted(st.faces)) and st.faces[-1] - st.faces[0] == 2
    ]
    assert len(columns) == 3
    out = intermediary(g, columns)
    # proper non-empty subsets of three columns: one (3 ways) gives 2 × 3, two (3 ways) 1 × 3
    assert len(out) == 2
    assert sorted(len(it.deletions) for it in out) == [3, 3]
    assert {it.mesh.n_faces for it in out} == {6, 3}
    assert all(it.provenance is None for it in out)


@pytest.mark.slow
def test_intermediary_enumerates_all_two_to_the_delta_n_combinations():
    inputs = cases.fig11()
    for sm in union(inputs).supermeshes:
        # Δn = 3 added strips (one from input 0, two from input 1), each a rule of its own:
        # every proper non-empty subset deletes cleanly, 2^3 - 2 = 6 of them, each once
        assert len(sm.dissimilar) == 3
        out = intermediary(sm)
        subsets = [d.strips for it in out for d in it.deletions]
        expected = {frozenset(c) for k in (1, 2) for c in combinations(sm.dissimilar, k)}
        assert len(subsets) == 6 and set(subsets) == expected
        for it in out:
            assert all(it.mesh.n_strips == 5 - len(d.strips) for d in it.deletions)
            assert it.provenance is not None
            assert sorted(it.provenance, key=str).count(COMMON) == sm.submesh.mesh.n_strips
        # deleting one input's added strips gives the other input
        for i, m in enumerate(inputs):
            theirs = frozenset(s for s in sm.dissimilar if sm.provenance[s] == 1 - i)
            (it,) = [it for it in out if any(d.strips == theirs for d in it.deletions)]
            assert is_isomorphic(it.mesh, m)


def test_intermediary_refuses_bad_strips():
    with pytest.raises(ValueError, match="strip 9"):
        intermediary(grid(2, 2), [9])
    with pytest.raises(ValueError, match="required"):
        intermediary(grid(2, 2))


@pytest.mark.slow
def test_fig11_family_like_the_paper():
    inputs = cases.fig11()
    h = hybrids(inputs)
    t = h.table
    # the paper: seven non-isomorphic hybrids, one 2-strip submesh, three 5-strip supermeshes
    # and three intermediary meshes with 3 to 4 strips
    assert len(t) == 7
    assert list(t[t.kind == "submesh"].n_strips) == [2]
    assert list(t[t.kind == "supermesh"].n_strips) == [5, 5, 5]
    inter = t[t.kind == "intermediary"]
    assert len(inter) == 3 and set(inter.n_strips) <= {3, 4}
    for a in range(len(h.meshes)):
        for b in range(a):
            assert not is_isomorphic(h.meshes[a], h.meshes[b])


@pytest.mark.slow
def test_every_hybrid_distance_checked_independently():
    inputs = cases.fig11()
    h = hybrids(inputs)
    for row, mesh in zip(h.table.itertuples(), h.meshes, strict=True):
        for i, m in enumerate(inputs):
            d = distance(mesh, m, fast=False).distance  # the plain Algorithm 1
            assert getattr(row, f"d_{i}") == d
            assert getattr(row, f"s_{i}") == m.n_strips - d
            assert not is_isomorphic(mesh, m)
        if row.kind == "supermesh":
            # it contains each input: the distance is the number of strips the input lacks
            assert [row.d_0, row.d_1] == [5 - 3, 5 - 4]
        if row.kind == "submesh":
            assert [row.d_0, row.d_1] == [3 - 2, 4 - 2]


@pytest.mark.slow
def test_provenance_of_supermesh_rows():
    inputs = cases.fig11()
    h = hybrids(inputs)
    for row, prov in zip(h.table.itertuples(), h.provenance, strict=True):
        assert len(prov) == row.n_strips
        if row.kind == "supermesh":
            assert prov.count(0) == 1 and prov.count(1) == 2 and prov.count(COMMON) == 2


def test_no_common_submesh_gives_an_empty_table_with_its_columns():
    h = hybrids(cases.table1_c())
    assert h.table.empty and h.meshes == ()
    assert {"kind", "n_strips", "d_0", "s_0", "d_1", "s_1"} <= set(h.table.columns)
