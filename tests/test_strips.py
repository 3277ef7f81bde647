"""Strips of hand-built meshes, with counts and shapes derived by hand."""

import networkx as nx
import pytest

from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.strips import strip_graph
from tests.meshes import l_shape, plus_shape


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 3), (4, 2), (6, 1)])
def test_grid_has_n_plus_m_open_strips(n, m):
    g = grid(n, m)
    strips = g.strips.strips
    assert len(strips) == n + m
    assert all(not s.closed and s.ends == ("boundary", "boundary") for s in strips)
    assert sorted(len(s.faces) for s in strips) == sorted([m] * n + [n] * m)
    # every face is crossed by exactly two strips, once each
    for f, (a, b) in enumerate(g.strips.face_strips):
        assert a != b
        assert f in strips[a].faces and f in strips[b].faces


def test_rungs_are_edges_with_consistent_sides():
    g = grid(3, 1)
    (column0,) = [s for s in g.strips if len(s.faces) == 1 and 0 in s.faces]
    # column 0 is one face (0, 2, 3, 1) crossed between its bottom and top edges or sides
    assert len(column0.rungs) == 2
    for s in g.strips:
        left, right = s.sides
        for a, b in s.rungs:
            assert (min(a, b), max(a, b)) in g.edges
        assert set(left).isdisjoint(right)
    row = max(g.strips, key=lambda s: len(s.faces))
    assert len(row.faces) == 3 and len(row.rungs) == 4
    sides = {min(side, side[::-1]) for side in row.sides}
    assert sides == {(0, 2, 4, 6), (1, 3, 5, 7)}


def test_ring_of_quads_has_one_closed_strip():
    a = annulus(7, 1)
    closed = [s for s in a.strips if s.closed]
    assert len(closed) == 1
    assert len(closed[0].faces) == 7 and len(closed[0].rungs) == 7
    assert closed[0].ends == ()
    assert len(a.strips) == 8  # the ring plus seven radial one-face strips
    left, right = closed[0].sides
    assert {frozenset(left), frozenset(right)} == {frozenset(range(7)), frozenset(range(7, 14))}


@pytest.mark.parametrize("k", [3, 4, 6])
def test_pole_disc_strips_end_at_and_turn_around_the_pole(k):
    d = pole_disc(k)
    ending = [s for s in d.strips if not s.closed]
    turning = [s for s in d.strips if s.closed]
    assert len(ending) == k and len(turning) == 1
    for s in ending:
        assert sorted(s.ends) == ["boundary", "pole"]
        assert (0, 0) in s.rungs
    ring = turning[0]
    assert len(ring.faces) == k
    # around the pole one side of the turning strip is the pole alone
    assert (0,) in ring.sides


def test_l_and_plus_shapes_strip_counts():
    assert len(l_shape().strips) == 4
    assert len(plus_shape().strips) == 6


def test_strip_graph_has_an_edge_per_face():
    g = grid(3, 2)
    sg = strip_graph(g)
    assert sg.number_of_nodes() == 5 and sg.number_of_edges() == 6
    # in a grid every row strip meets every column strip exactly once
    simple = nx.Graph(sg)
    assert nx.is_isomorphic(simple, nx.complete_bipartite_graph(3, 2))


def test_self_crossing_strip_crosses_one_face_in_both_directions():
    from grammar_evo.grammar.addition import add_strip
    from grammar_evo.grammar.deletion import delete_strips

    # a figure-eight polyedge through the centre vertex 12 of a 4x4 grid
    result = add_strip(grid(4, 4), (12, 17, 16, 11, 12, 13, 8, 7, 12))
    m = result.mesh
    s = result.strip
    strip = m.strips[s]
    twice = [f for f in set(strip.faces) if strip.faces.count(f) == 2]
    assert len(twice) == 1
    assert m.strips.face_strips[twice[0]] == (s, s)
    assert sorted(strip.directions[i] for i, f in enumerate(strip.faces) if f == twice[0]) == [0, 1]
    # the strip graph has a self-loop at that face; deleting the strip restores the grid
    from grammar_evo.mesh.strips import strip_graph

    assert strip_graph(m).number_of_edges(s, s) == 1
    back = delete_strips(m, [s])
    assert back.keeps_topology and back.mesh.n_strips == 8
