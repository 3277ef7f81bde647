"""Union–find classes against networkx's connected components."""

from __future__ import annotations

import networkx as nx
from hypothesis import given
from hypothesis import strategies as st

from grammar_evo.mesh.unionfind import least_members


@given(st.integers(1, 40).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=60))))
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
