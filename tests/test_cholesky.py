"""The one bordered banded Cholesky: solves against independent solvers (scipy's SuperLU,
numpy's dense LAPACK), and singular matrices caught by its relative pivot tolerance."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.linalg import spsolve

from grammar_evo.geometry.densify import densify
from grammar_evo.linalg.cholesky import (
    BandedPattern,
    SingularMatrixError,
    factorise_elements,
)
from grammar_evo.linalg.node_blocks import factorise_node_blocks
from grammar_evo.linalg.ordering import bordered_order, dof_order
from grammar_evo.mechanics import STEEL_S235, FrameModel, support_mask
from grammar_evo.mechanics.frame import assemble, factorise
from grammar_evo.mesh.primitives import grid


def laplacian_entries(
    edges: np.ndarray, q: np.ndarray, shift: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """COO entries (both triangles, duplicates to be summed) of ``Cᵀ diag(q) C + diag(shift)``
    for the edge-vertex incidence ``C`` of ``edges``."""
    u, v = edges[:, 0], edges[:, 1]
    n = shift.size
    rows = np.concatenate([u, v, u, v, np.arange(n)])
    cols = np.concatenate([u, v, v, u, np.arange(n)])
    return rows, cols, np.concatenate([q, q, -q, -q, shift])


@st.composite
def spd_systems(draw):
    """A random weighted graph Laplacian plus a positive diagonal, an elimination order and a
    border size: the matrices of the force density and smoothing equations."""
    n = draw(st.integers(1, 30))
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=80))
    edges = np.array([p for p in pairs if p[0] != p[1]], dtype=np.int64).reshape(-1, 2)
    q = np.array(draw(st.lists(st.floats(0.01, 100.0), min_size=len(edges), max_size=len(edges))))
    shift = np.array(draw(st.lists(st.floats(0.01, 10.0), min_size=n, max_size=n)))
    order = np.array(draw(st.permutations(range(n))), dtype=np.int64)
    return edges, q, shift, order, draw(st.integers(0, min(n, 6)))


class TestSolves:
    @pytest.mark.slow
    @settings(max_examples=80, deadline=None)
    @given(spd_systems(), st.integers(1, 3), st.booleans())
    def test_random_spd_pattern_against_spsolve(self, system, k, default_order):
        edges, q, shift, order, n_border = system
        n = shift.size
        rows, cols, values = laplacian_entries(edges, q, shift)
        rhs = np.random.default_rng(n).standard_normal((n, k))
        matrix = sp.coo_matrix((values, (rows, cols)), shape=(n, n)).tocsc()
        expected = spsolve(matrix, rhs).reshape(n, k)
        if default_order:
            pattern = BandedPattern(n, rows, cols)
        else:
            pattern = BandedPattern(n, rows, cols, order=order, n_border=n_border)
        chol = pattern.factorise(values)
        assert chol.n_border == (0 if default_order else n_border)
        np.testing.assert_allclose(chol.solve(rhs), expected, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(chol.solve(rhs[:, 0]), expected[:, 0], rtol=1e-8, atol=1e-10)

    @settings(max_examples=40, deadline=None)
    @given(spd_systems(), st.integers(1, 12), st.integers(1, 5))
    def test_half_solves_give_the_schur_term_and_the_solution(self, system, k, groups):
        edges, q, shift, order, n_border = system
        n = shift.size
        rows, cols, values = laplacian_entries(edges, q, shift)
        rng = np.random.default_rng(n + k)
        # sparse columns, as a coupling block's: their first non-zeros fall all along the band
        coupling = rng.standard_normal((n, k)) * (rng.random((n, k)) < 0.3)
        dense = sp.coo_matrix((values, (rows, cols)), shape=(n, n)).toarray()
        expected = coupling.T @ np.linalg.solve(dense, coupling)
        chol = BandedPattern(n, rows, cols, order=order, n_border=n_border).factorise(values)
        half = chol.half_solve(coupling, groups=groups)
        assert half.shape == (n, k)
        np.testing.assert_allclose(half.T @ half, expected, rtol=1e-8, atol=1e-9)
        # and the back half completes the solve
        np.testing.assert_allclose(
            chol.back_solve(half), np.linalg.solve(dense, coupling), rtol=1e-8, atol=1e-9
        )

    def test_random_element_assembly_against_dense_solve(self):
        rng = np.random.default_rng(3)
        n, m, d = 40, 90, 4
        unknowns = rng.integers(-1, n, size=(m, d))
        unknowns[:, 0] = np.arange(m) % n  # every unknown gets stiffness
        unknowns[:20, 1] = 7  # unknown 7 is a hub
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

    @pytest.mark.parametrize("border", [[], [4], [4, 0, 9]])
    def test_node_blocks_with_fixed_unknowns_against_dense_solve(self, border):
        # random SPD element matrices on node pairs (a repeated pair, both orientations), some
        # unknowns fixed: the free part must solve as numpy's dense solve of the free rows,
        # the fixed unknowns must come back zero
        rng = np.random.default_rng(5)
        n, d = 12, 3
        edges = np.vstack(
            [
                np.column_stack([np.arange(n), (np.arange(n) + 1) % n])[::-1],
                [[5, 0], [3, 9], [9, 3], [4, 7], [2, 4], [4, 11], [9, 0], [4, 9]],
            ]
        )
        factors = rng.standard_normal((len(edges), 2 * d, 2 * d))
        matrices = factors @ np.swapaxes(factors, 1, 2) + 0.1 * np.eye(2 * d)
        fixed = np.zeros(n * d, dtype=bool)
        fixed[[0, 1, 13, 14, 29]] = True
        dense = np.zeros((n * d, n * d))
        for (a, b), k in zip(edges, matrices, strict=True):
            idx = np.r_[d * a : d * a + d, d * b : d * b + d]
            dense[np.ix_(idx, idx)] += k
        free = ~fixed
        rhs = rng.standard_normal((n * d, 2))
        rhs[fixed] = 0.0
        expected = np.zeros_like(rhs)
        expected[free] = np.linalg.solve(dense[np.ix_(free, free)], rhs[free])
        band = [i for i in rng.permutation(n) if i not in border]
        chol = factorise_node_blocks(matrices, edges, np.array(band + border), len(border), fixed)
        assert chol.n_border == d * len(border)
        np.testing.assert_allclose(chol.solve(rhs), expected, rtol=1e-9, atol=1e-12)

    def test_node_blocks_name_the_free_unknown_without_stiffness(self):
        # two nodes joined by a spring on their first unknowns; node 1's second unknown
        # (unknown 3) has no stiffness and is free, node 0's (unknown 1) is fixed
        spring = np.zeros((4, 4))
        spring[np.ix_([0, 2], [0, 2])] = [[1.0, -1.0], [-1.0, 1.0]]
        spring[1, 1] = 1.0
        fixed = np.array([True, True, False, False])
        with pytest.raises(SingularMatrixError) as caught:
            factorise_node_blocks(spring[None], np.array([[0, 1]]), np.array([0, 1]), 0, fixed)
        assert caught.value.index == 3

    def test_spoked_wheel_puts_its_hub_in_the_border_and_solves_exactly(self):
        model = star_frame(48)
        asm = assemble(model)
        chol = factorise(asm)
        assert chol.n_border == 6  # the hub's six DOFs
        rhs = np.random.default_rng(0).standard_normal((asm.n_free, 2))
        np.testing.assert_allclose(
            chol.solve(rhs), spsolve(asm.stiffness, rhs), rtol=1e-8, atol=1e-14
        )

    def test_frame_factor_in_halves_gives_the_energy_norm_and_the_solution(self):
        # the wheel is pinned at every third rim node (fixed DOFs kept as unit rows), its hub in the
        # border: the forward half's squared norms are rᵀK⁻¹r, the back half completes the solve
        asm = assemble(star_frame(48))
        chol = factorise(asm)
        rhs = np.random.default_rng(1).standard_normal((asm.n_free, 2))
        expected = spsolve(asm.stiffness, rhs)
        half = chol.half_solve(rhs)
        np.testing.assert_allclose(half.T @ half, rhs.T @ expected, rtol=1e-8)
        np.testing.assert_allclose(chol.back_solve(half), expected, rtol=1e-8, atol=1e-14)

    def test_scale_of_the_matrix_does_not_matter(self):
        # the tolerance is relative: a well-posed system in tiny or huge units still solves
        edges = np.array([[0, 1], [1, 2], [2, 3]])
        rows, cols, values = laplacian_entries(edges, np.ones(3), np.array([1.0, 0, 0, 0]))
        for unit in (1e-30, 1.0, 1e30):
            chol = BandedPattern(4, rows, cols).factorise(unit * values)
            # a chain held at one end: x_k = 1/unit for a unit load at the free end
            np.testing.assert_allclose(
                chol.solve(np.array([0, 0, 0, 1.0])),
                [1 / unit, 2 / unit, 3 / unit, 4 / unit],
                rtol=1e-12,
            )


def star_frame(spokes: int, supported: bool = True) -> FrameModel:
    """A hub at the origin with ``spokes`` bars out to a ring that is pinned when
    ``supported``, the ring nodes also joined to each other (a spoked wheel)."""
    angles = 2 * np.pi * np.arange(spokes) / spokes
    ring = np.column_stack([3.0 * np.cos(angles), 3.0 * np.sin(angles), 0.2 * np.sin(3 * angles)])
    nodes = np.vstack([[0.0, 0.0, 0.5], ring])
    spoke = np.column_stack([np.zeros(spokes, dtype=np.int64), 1 + np.arange(spokes)])
    rim = np.column_stack([1 + np.arange(spokes), 1 + (np.arange(spokes) + 1) % spokes])
    supports = support_mask(
        spokes + 1, pinned=(1 + np.arange(0, spokes, 3)).tolist() if supported else []
    )
    return FrameModel(
        nodes,
        np.vstack([spoke, rim]),
        supports,
        E=STEEL_S235.E,
        G=STEEL_S235.G,
        A=1.3e-3,
        Iy=2e-6,
        Iz=2e-6,
        J=4e-6,
    )


class TestSingular:
    @pytest.mark.parametrize("density", [1, 2])
    def test_grid_laplacians_with_nothing_fixed_are_singular(self, density):
        # the force density matrix with no fixed vertex is a graph Laplacian, whose constant
        # vector is in its kernel; LAPACK's last pivot is rounding, often slightly positive
        for p in range(1, 6):
            for q in range(1, 5):
                mesh = densify(grid(p, q, (float(p), float(q))), density)
                n = mesh.n_vertices
                rows, cols, values = laplacian_entries(
                    mesh.edges, np.ones(mesh.n_edges), np.zeros(n)
                )
                pattern = BandedPattern(n, rows, cols, order=mesh.vertex_order)
                for force_density in range(1, 9):
                    with pytest.raises(SingularMatrixError):
                        pattern.factorise(force_density * values)

    @pytest.mark.parametrize("unit", [1e-20, 1.0, 1e20])
    def test_nearly_singular_pair_is_singular_in_any_unit(self, unit):
        # [[1, c], [c, 1]] has the pivots 1 and 1 - c²: 2e-14 here, far below the tolerance
        c = 1.0 - 1e-14
        pattern = BandedPattern(2, [0, 1, 0, 1], [0, 1, 1, 0], order=[1, 0])
        with pytest.raises(SingularMatrixError, match="pivot") as caught:
            pattern.factorise(unit * np.array([1.0, 1.0, c, c]))
        assert caught.value.index == 0  # eliminated last

    def test_zero_diagonal_names_its_unknown(self):
        pattern = BandedPattern(3, [0, 2, 0, 2], [0, 2, 2, 0])
        with pytest.raises(SingularMatrixError, match="diagonal") as caught:
            pattern.factorise([2.0, 2.0, 1.0, 1.0])
        assert caught.value.index == 1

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

    def test_unsupported_wheel_fails_in_its_border(self):
        # with no supports, the wheel's six rigid-body modes end in the border, the hub's
        # DOFs, eliminated last
        asm = assemble(star_frame(48, supported=False))
        order, n_border = dof_order(bordered_order(49, asm.model.elements), asm.free)
        assert n_border == 6
        with pytest.raises(SingularMatrixError) as caught:
            factorise_elements(asm.element_stiffness, asm.element_reduced, order, n_border)
        assert caught.value.index in order[-n_border:]
