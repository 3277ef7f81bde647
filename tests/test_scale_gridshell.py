"""The scalable gridshell family: each member has g genes, a symmetric disc on the ellipse, the
strips its rules add (counted by hand), and contains the smaller members."""

import numpy as np
import pytest

from grammar_evo.design.groups import best_automorphism, mirror
from grammar_evo.design.registry import get_problem
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import is_isomorphic
from problems.catalog import gridshell_mesh
from problems.gridshell import SEMI_AXES
from problems.scale_gridshell import MEMBERS, scale_gridshell_space, van_der_corput

# member -> (rings, column pairs, row pairs) added to the ten-strip base: g - 6 additions in
# the cycle ring, columns, rows (g = 16: ten additions = three cycles and a ring)
ADDED = {8: (1, 1, 0), 12: (2, 2, 2), 16: (4, 3, 3), 20: (5, 5, 4), 24: (6, 6, 6), 32: (9, 9, 8)}
SLOW = (20, 24, 32)  # 3 s, 6 s and 27 s to build
MEMBER_PARAMS = [pytest.param(g, marks=pytest.mark.slow) if g in SLOW else g for g in ADDED]


def test_van_der_corput_halves_the_gaps():
    assert [van_der_corput(k) for k in range(7)] == [
        1 / 2,
        1 / 4,
        3 / 4,
        1 / 8,
        5 / 8,
        3 / 8,
        7 / 8,
    ]


def test_growth_cycles_ring_columns_rows_at_van_der_corput_positions():
    # cycle 0 at 7.5 m / 2 and 5 m / 2, cycle 1 at a quarter of the semi-axes
    assert [r.label for r in MEMBERS[12].rules] == [
        "ring",
        "columns at x = ±3.75",
        "rows at y = ±2.5",
        "ring",
        "columns at x = ±1.875",
        "rows at y = ±1.25",
    ]
    assert MEMBERS[8].rules == MEMBERS[12].rules[:2]


def test_every_member_is_pinned():
    assert set(ADDED) == set(MEMBERS)


@pytest.mark.parametrize("g", MEMBER_PARAMS)
def test_member_has_g_genes_and_the_strips_its_rules_add(g):
    space = scale_gridshell_space(g)
    rings, column_pairs, row_pairs = ADDED[g]
    assert space.n_genes == g == 6 + rings + column_pairs + row_pairs
    assert space.supermesh.n_strips == 10 + rings + 2 * column_pairs + 2 * row_pairs
    # the base's groups (four single strips, the column pair, the four half columns), a single
    # strip per ring and a group of two per pair
    sizes = sorted(len(group) for group in space.groups)
    assert sizes == sorted([1] * (4 + rings) + [2] * (1 + column_pairs + row_pairs) + [4])


@pytest.mark.parametrize("g", MEMBER_PARAMS)
def test_supermesh_is_a_disc_on_the_ellipse_with_both_mirrors(g):
    mesh = scale_gridshell_space(g).supermesh
    assert mesh.n_boundaries == 1 and mesh.euler_characteristic == 1
    assert all(len(face) == 4 for face in mesh.faces)
    a, b = SEMI_AXES
    xy = mesh.vertices[sorted({v for e in mesh.boundary_edges for v in e}), :2]
    assert np.allclose((xy[:, 0] / a) ** 2 + (xy[:, 1] / b) ** 2, 1.0)
    for axis in ("x", "y"):
        phi, err = best_automorphism(mesh, mirror(axis))
        assert err < 0.05
        assert any(phi[v] != v for v in range(mesh.n_vertices))


@pytest.mark.parametrize("small, large", [(8, 12), (12, 16)])
def test_members_are_nested(small, large):
    # additions append faces, so earlier strips keep their numbers: deleting the later ones
    # gives the smaller member back
    inner = scale_gridshell_space(small).supermesh
    outer = scale_gridshell_space(large).supermesh
    back = delete_strips(outer, range(inner.n_strips, outer.n_strips))
    assert back.keeps_topology and is_isomorphic(back.mesh, inner)


def test_smallest_member_contains_the_registered_gridshell():
    mesh = scale_gridshell_space(8).supermesh
    base = gridshell_mesh()
    back = delete_strips(mesh, range(base.n_strips, mesh.n_strips))
    assert back.keeps_topology and is_isomorphic(back.mesh, base)


def test_registered_with_the_gridshell_evaluator():
    problem = get_problem("scale_gridshell", g=8)
    gridshell = get_problem("gridshell")
    assert problem.objectives == gridshell.objectives == ("LP", "C", "D", "S")
    assert problem.evaluator.config == gridshell.evaluator.config
    assert problem.space.n_genes == 8


def test_unknown_member():
    with pytest.raises(ConfigError, match="g must be one of"):
        get_problem("scale_gridshell", g=10)
