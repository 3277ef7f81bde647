"""Bandwidth-reducing node orders, the zig-zag order of a loop and the DOF order of a frame."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import reverse_cuthill_mckee as scipy_rcm

from grammar_evo.linalg.ordering import (
    BorderedOrder,
    adjacency,
    bandwidth,
    bordered_order,
    dof_order,
    pseudo_peripheral_node,
    rcm_order,
    reverse_cuthill_mckee,
    zigzag_order,
)


def grid_edges(p: int, q: int) -> np.ndarray:
    """Edges of a p × q grid of nodes, node (i, j) numbered i * q + j."""
    index = np.arange(p * q).reshape(p, q)
    return np.vstack(
        [
            np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()]),
            np.column_stack([index[:-1].ravel(), index[1:].ravel()]),
        ]
    )


def fan_edges(rings: int, spokes: int) -> np.ndarray:
    """A disc of ``rings`` rings of ``spokes`` nodes around a hub (node 0), every ring node
    joined to its ring neighbours and radially; the first ring is joined to the hub."""
    ring = 1 + np.arange(rings * spokes).reshape(rings, spokes)
    around = np.column_stack([ring.ravel(), np.roll(ring, -1, axis=1).ravel()])
    radial = np.column_stack([ring[:-1].ravel(), ring[1:].ravel()])
    hub = np.column_stack([np.zeros(spokes, dtype=np.int64), ring[0]])
    return np.vstack([around, radial, hub])


class TestOrders:
    def test_path_from_its_middle_reaches_an_end(self):
        edges = np.column_stack([np.arange(9), np.arange(1, 10)])
        graph = adjacency(10, edges)
        assert pseudo_peripheral_node(graph, 5) in (0, 9)
        order = reverse_cuthill_mckee(graph)
        assert bandwidth(order, edges) == 1

    @pytest.mark.parametrize("p, q", [(3, 7), (6, 6), (10, 4)])
    def test_grid_gets_about_the_band_of_its_short_side(self, p, q):
        # no order beats min(p, q), the band of numbering along the short side; CM from a
        # corner numbers the grid by anti-diagonals of at most min(p, q) nodes, and a node's
        # neighbour on the next diagonal comes at most one diagonal length plus one later
        edges = grid_edges(p, q)
        order = reverse_cuthill_mckee(adjacency(p * q, edges))
        assert sorted(order.tolist()) == list(range(p * q))
        assert min(p, q) <= bandwidth(order, edges) <= min(p, q) + 1

    def test_pseudo_peripheral_start_beats_the_least_degree_start(self):
        # a fan disc: scipy starts at a least-degree ring node; the pseudo-peripheral start
        # is on the outer ring too, but opposite the hub's worst side — never worse
        edges = fan_edges(6, 12)
        n = 1 + 6 * 12
        ours = bandwidth(reverse_cuthill_mckee(adjacency(n, edges)), edges)
        graph = sp.csr_matrix((np.ones(len(edges)), edges.T), shape=(n, n))
        theirs = bandwidth(scipy_rcm(graph + graph.T, symmetric_mode=True), edges)
        assert ours <= theirs

    def test_components_and_isolated_nodes_are_all_ordered(self):
        edges = np.array([[0, 1], [1, 2], [4, 5], [5, 6], [6, 4]])
        order = reverse_cuthill_mckee(adjacency(8, edges))
        assert sorted(order.tolist()) == list(range(8))
        # each component numbered in one block: the path 0-1-2 from an end (band 1), the
        # triangle 4-5-6 in three consecutive places (band 2, its least); interleaving the
        # components would widen the band
        assert bandwidth(order, edges[:2]) == 1 and bandwidth(order, edges[2:]) == 2

    @settings(max_examples=60, deadline=None)
    @given(
        st.integers(1, 30).flatmap(
            lambda n: st.tuples(
                st.just(n),
                st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=60),
            )
        )
    )
    def test_every_order_is_a_permutation(self, case):
        n, pairs = case
        edges = np.array([p for p in pairs if p[0] != p[1]], dtype=np.int64).reshape(-1, 2)
        order = reverse_cuthill_mckee(adjacency(n, edges))
        assert sorted(order.tolist()) == list(range(n))
        bordered = bordered_order(n, edges)
        both = np.concatenate([bordered.band, bordered.border])
        assert sorted(both.tolist()) == list(range(n))

    def test_hub_goes_to_the_border_when_it_narrows_the_band(self):
        edges = fan_edges(8, 40)
        n = 1 + 8 * 40
        result = bordered_order(n, edges)
        assert result.border.tolist() == [0]
        inner = edges[~np.isin(edges, result.border).any(axis=1)]
        assert (
            bandwidth(result.band, inner)
            < bandwidth(reverse_cuthill_mckee(adjacency(n, edges)), edges) / 2
        )

    def test_hub_that_does_not_widen_the_band_stays_in_it(self):
        # a 20 x 20 grid, whose RCM levels are its anti-diagonals (band 20, the corner (19, 19)
        # first), and a hub joined to twelve nodes (above √401 / 2) of the five levels next to
        # that corner, whose positions span less than 20: put back among them it widens
        # nothing, so the border (cost 20² + 2·20 per row against 20²) does not pay
        edges = grid_edges(20, 20)
        near = [i * 20 + j for i in range(20) for j in range(20) if i + j >= 34][:12]
        edges = np.vstack([edges, np.column_stack([np.full(12, 400), near])])
        result = bordered_order(401, edges)
        assert result.border.size == 0
        assert sorted(result.band.tolist()) == list(range(401))
        assert bandwidth(result.band, edges) == 20

    def test_no_border_without_hubs(self):
        result = bordered_order(40, grid_edges(5, 8))
        assert result.border.size == 0


class TestOtherOrders:
    def test_rcm_order_ignores_the_diagonal_and_orders_by_the_pattern(self):
        # a path 0-1-...-9 given as a symmetric matrix pattern, diagonal included
        u = np.arange(9)
        rows = np.concatenate([u, u + 1, np.arange(10)])
        cols = np.concatenate([u + 1, u, np.arange(10)])
        order = rcm_order(10, rows, cols)
        assert sorted(order.tolist()) == list(range(10))
        assert bandwidth(order, np.column_stack([u, u + 1])) == 1

    @pytest.mark.parametrize("n", [1, 2, 3, 8, 9, 40])
    def test_zigzag_gives_a_cycle_a_band_of_two(self, n):
        order = zigzag_order(n)
        assert sorted(order.tolist()) == list(range(n))
        ring = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
        # a cycle of n >= 3 cannot be numbered with band 1: its two ends would meet
        assert bandwidth(order, ring[ring[:, 0] != ring[:, 1]]) == min(2, n - 1)
        assert order[:5].tolist() == [0, 1, n - 1, 2, n - 2][:n]

    def test_dof_order_keeps_a_node_together_and_puts_the_border_last(self):
        free = np.ones(18, dtype=bool)
        free[[0, 1, 2, 13]] = False  # node 0 pinned, node 2 without its uy
        # reduced numbering: node 0 -> 0..2 (rx ry rz), node 1 -> 3..8, node 2 -> 9..13
        order, n_border = dof_order(BorderedOrder(np.array([2, 0]), np.array([1])), free)
        assert order.tolist() == [9, 10, 11, 12, 13, 0, 1, 2, 3, 4, 5, 6, 7, 8]
        assert n_border == 6


def reference_rcm(n: int, edges: np.ndarray) -> tuple[list[int], dict[int, int]]:
    """Reverse Cuthill–McKee by the textbook definition, in plain Python: neighbours by
    (degree, index), each component (by least node) from George and Liu's pseudo-peripheral
    node found from its least-degree node (least index among ties; components of one or two
    nodes in index order). Returns the order and each start's pseudo-peripheral node."""
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for a, b in edges.tolist():
        neighbours[a].append(b)
        neighbours[b].append(a)
    degree = [len(x) for x in neighbours]
    for x in neighbours:
        x.sort(key=lambda v: (degree[v], v))

    def distances(root: int) -> dict[int, int]:
        found, queue = {root: 0}, deque([root])
        while queue:
            v = queue.popleft()
            for w in neighbours[v]:
                if w not in found:
                    found[w] = found[v] + 1
                    queue.append(w)
        return found

    def peripheral(start: int) -> int:
        node, level = start, distances(start)
        while True:
            height = max(level.values())
            candidate = min((v for v in level if level[v] == height), key=lambda v: (degree[v], v))
            candidate_level = distances(candidate)
            if max(candidate_level.values()) <= height:
                return node
            node, level = candidate, candidate_level

    order: list[int] = []
    roots: dict[int, int] = {}
    placed: set[int] = set()
    for first in range(n):
        if first in placed:
            continue
        members = sorted(distances(first))
        placed.update(members)
        for v in members:
            roots[v] = peripheral(v)
        if len(members) <= 2:
            order += members
            continue
        root = roots[min(members, key=lambda v: (degree[v], v))]
        visit, queue, seen = [root], deque([root]), {root}
        while queue:
            for w in neighbours[queue.popleft()]:
                if w not in seen:
                    seen.add(w)
                    visit.append(w)
                    queue.append(w)
        order += visit
    return order[::-1], roots


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 30), st.lists(st.tuples(st.integers(0, 29), st.integers(0, 29)), max_size=70))
def test_rcm_and_peripheral_nodes_match_the_textbook_definition(n, pairs):
    edges = np.array([(a % n, b % n) for a, b in pairs if a % n != b % n], dtype=np.int64)
    edges = edges.reshape(-1, 2)
    order, roots = reference_rcm(n, edges)
    graph = adjacency(n, edges)
    assert reverse_cuthill_mckee(graph).tolist() == order
    assert rcm_order(n, edges[:, 0], edges[:, 1]).tolist() == order
    for start, root in roots.items():
        assert pseudo_peripheral_node(graph, start) == root


def test_bordered_order_takes_the_narrower_level_structure_of_a_spider():
    # node 1 holds the leaves 0, 4, 5 and the path 2-3: with four neighbours it needs a band
    # of 2 (e.g. 3, 2, 0, 1, 4, 5). Cuthill–McKee from the leaf 0 numbers 1's children by
    # degree, 4 and 5 before 2, so 2 comes three places after 1; the level structures from
    # both ends of the diameter 0 ... 3 put 2 in a level of its own and reach the band of 2
    edges = np.array([[0, 1], [1, 2], [1, 4], [1, 5], [2, 3]])
    assert bandwidth(rcm_order(6, edges[:, 0], edges[:, 1]), edges) == 3
    nodes = bordered_order(6, edges)
    assert nodes.border.size == 0
    assert sorted(nodes.band.tolist()) == list(range(6))
    assert bandwidth(nodes.band, edges) == 2


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.lists(st.tuples(st.integers(0, 39), st.integers(0, 39)), max_size=90))
def test_bordered_order_is_never_wider_than_rcm(n, pairs):
    edges = np.array([(a % n, b % n) for a, b in pairs if a % n != b % n], dtype=np.int64)
    edges = edges.reshape(-1, 2)
    nodes = bordered_order(n, edges)
    order = np.concatenate([nodes.band, nodes.border])
    assert sorted(order.tolist()) == list(range(n))
    if nodes.border.size == 0:
        assert bandwidth(nodes.band, edges) <= bandwidth(
            rcm_order(n, edges[:, 0], edges[:, 1]), edges
        )
