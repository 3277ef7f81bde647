"""Bandwidth-reducing node orders and the bordered-band Cholesky factorisation."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import reverse_cuthill_mckee as scipy_rcm

from grammar_evo.linalg.cholesky import SingularMatrixError, factorise_elements
from grammar_evo.linalg.ordering import (
    adjacency,
    bandwidth,
    bordered_order,
    pseudo_peripheral_node,
    reverse_cuthill_mckee,
)
from grammar_evo.mechanics import STEEL_S235, AnalysisError, FrameModel, analyse, support_mask
from grammar_evo.mechanics.frame import assemble, factorise


def grid_edges(p: int, q: int) -> np.ndarray:
    """Edges of a p × q grid of nodes, node (i, j) numbered i * q + j."""
    index = np.arange(p * q).reshape(p, q)
    return np.vstack([np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()]),
                      np.column_stack([index[:-1].ravel(), index[1:].ravel()])])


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

    @settings(max_examples=60, deadline=None)
    @given(st.integers(1, 30).flatmap(lambda n: st.tuples(
        st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)),
                             max_size=60))))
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
        assert bandwidth(result.band, inner) < bandwidth(reverse_cuthill_mckee(
            adjacency(n, edges)), edges) / 2

    def test_no_border_without_hubs(self):
        result = bordered_order(40, grid_edges(5, 8))
        assert result.border.size == 0


def star_frame(spokes: int, supported: bool = True) -> FrameModel:
    """A hub at the origin with ``spokes`` bars out to a ring that is pinned when
    ``supported``, the ring nodes also joined to each other (a spoked wheel)."""
    angles = 2 * np.pi * np.arange(spokes) / spokes
    ring = np.column_stack([3.0 * np.cos(angles), 3.0 * np.sin(angles), 0.2 * np.sin(3 * angles)])
    nodes = np.vstack([[0.0, 0.0, 0.5], ring])
    spoke = np.column_stack([np.zeros(spokes, dtype=np.int64), 1 + np.arange(spokes)])
    rim = np.column_stack([1 + np.arange(spokes), 1 + (np.arange(spokes) + 1) % spokes])
    supports = support_mask(spokes + 1, pinned=(1 + np.arange(0, spokes, 3)).tolist()
                            if supported else [])
    return FrameModel(nodes, np.vstack([spoke, rim]), supports, E=STEEL_S235.E,
                      G=STEEL_S235.G, A=1.3e-3, Iy=2e-6, Iz=2e-6, J=4e-6)


class TestBorderedFactorisation:
    def test_random_spd_assembly_against_dense_solve(self):
        rng = np.random.default_rng(3)
        n, m, d = 40, 90, 4
        unknowns = rng.integers(-1, n, size=(m, d))
        unknowns[:, 0] = np.arange(m) % n  # every unknown gets stiffness
        unknowns[: 20, 1] = 7  # unknown 7 is a hub
        factors = rng.standard_normal((m, d, d))
        matrices = factors @ np.swapaxes(factors, 1, 2) + 0.1 * np.eye(d)
        dense = np.zeros((n, n))
        for e in range(m):
            live = np.flatnonzero(unknowns[e] >= 0)
            idx = unknowns[e, live]
            np.add.at(dense, (idx[:, None], idx[None, :]), matrices[e][np.ix_(live, live)])
        rhs = rng.standard_normal((n, 3))
        expected = np.linalg.solve(dense, rhs)
        for border in ([], [7], [7, 3, 11, 20, 33]):
            n_border = len(border)
            order = np.concatenate([np.setdiff1d(np.arange(n), border), border]).astype(int)
            chol = factorise_elements(matrices, unknowns, order, n_border)
            assert chol.n_border == n_border
            np.testing.assert_allclose(chol.solve(rhs), expected, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(chol.solve(rhs[:, 0]), expected[:, 0], rtol=1e-9,
                                       atol=1e-12)

    def test_spoked_wheel_puts_its_hub_in_the_border_and_solves_exactly(self):
        model = star_frame(48)
        asm = assemble(model)
        chol = factorise(asm)
        assert chol.n_border == 6  # the hub's six DOFs
        rhs = np.random.default_rng(0).standard_normal((asm.n_free, 2))
        dense = asm.stiffness.toarray()
        np.testing.assert_allclose(chol.solve(rhs), np.linalg.solve(dense, rhs), rtol=1e-8,
                                   atol=1e-14)

    def test_singular_border_is_a_mechanism(self):
        # the same wheel with no supports: its six rigid-body modes end in the border, the
        # last unknowns eliminated
        model = star_frame(48, supported=False)
        with pytest.raises(AnalysisError, match="mechanism"):
            analyse(model, np.zeros((model.n_nodes, 6)) + [0, 0, -1e3, 0, 0, 0])

    def test_non_positive_border_pivot_names_a_border_unknown(self):
        # two springs in a chain 0-1-2 with nothing held: K is singular (a rigid
        # translation); unknowns 0 and 1 form the band, 2 the border, whose Schur
        # complement 1 - 1 = 0 holds the zero pivot
        spring = [[1.0, -1.0], [-1.0, 1.0]]
        matrices = np.array([spring, spring])
        unknowns = np.array([[0, 1], [1, 2]])
        with pytest.raises(SingularMatrixError) as caught:
            factorise_elements(matrices, unknowns, np.array([0, 1, 2]), 1)
        assert caught.value.index == 2
