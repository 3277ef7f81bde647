"""Union–find classes against networkx's connected components."""

from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given
from hypothesis import strategies as st

from grammar_evo.mesh.unionfind import least_members


@given(
    st.integers(1, 40).flatmap(
        lambda n: st.tuples(
            st.just(n),
            st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=60),
        )
    )
)
def test_classes_are_the_components_named_by_their_least_member(case):
    n, pairs = case
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(pairs)
    expected = [0] * n
    for component in nx.connected_components(graph):
        for v in component:
            expected[v] = min(component)
    assert least_members(n, pairs) == expected


def test_no_pairs_leaves_every_element_alone():
    assert least_members(4, []) == [0, 1, 2, 3]


def test_an_element_outside_the_range_is_named():
    with pytest.raises(IndexError, match=r"\(2, 4\)"):
        least_members(4, [(0, 1), (2, 4)])
    with pytest.raises(IndexError, match=r"\(-1, 0\)"):
        least_members(4, [(-1, 0)])


def test_a_chain_merged_from_the_top_is_named_by_its_bottom():
    # pairs (k, k + 1) from the top: each merge hangs a class under a smaller one
    assert least_members(6, [(4, 5), (3, 4), (2, 3), (1, 2), (0, 1)]) == [0] * 6
    assert least_members(6, [(5, 4), (1, 3), (3, 5)]) == [0, 1, 2, 1, 1, 1]
