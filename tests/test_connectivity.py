"""The structural test for singular systems: parts of a graph that no held vertex reaches."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.linalg.connectivity import unheld_part


@st.composite
def held_graphs(draw):
    n = draw(st.integers(1, 25))
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=40))
    held = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    return n, np.array(pairs, dtype=np.int64).reshape(-1, 2), held


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(held_graphs())
def test_unheld_part_against_networkx(case):
    n, edges, held = case
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(edges.tolist())
    unheld = [part for part in nx.connected_components(graph) if not held[list(part)].any()]
    part = unheld_part(n, edges, held)
    if not unheld:
        assert part.size == 0
        return
    # the part holding the least vertex that nothing holds
    expected = min(unheld, key=min)
    assert part.tolist() == sorted(expected)


def test_a_path_held_at_one_end_and_a_loose_pair():
    edges = np.array([[0, 1], [1, 2], [4, 3]])
    held = np.array([True, False, False, False, False])
    assert unheld_part(5, edges, held).tolist() == [3, 4]
    held[4] = True
    assert unheld_part(5, edges, held).size == 0


def test_repeated_edges_and_loops_are_one_edge():
    # a bar given twice, a loop: neither holds anything nor splits a part
    edges = np.array([[0, 1], [1, 0], [0, 1], [1, 1], [2, 2]])
    assert unheld_part(3, edges, np.array([False, False, True])).tolist() == [0, 1]
    assert unheld_part(3, edges, np.array([False, True, True])).size == 0


def test_an_isolated_vertex_is_a_part_of_its_own():
    assert unheld_part(3, np.array([[0, 1]]), np.array([True, False, False])).tolist() == [2]


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="edge 1 \\[2, 5\\]"):
        unheld_part(4, np.array([[0, 1], [2, 5]]), np.zeros(4, dtype=bool))
    with pytest.raises(ValueError, match="bool mask of shape \\(4,\\)"):
        unheld_part(4, np.array([[0, 1]]), np.zeros(3, dtype=bool))
