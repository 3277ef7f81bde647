"""Density reduction: the paper's "redundant denser versions of the same topology"."""

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import density_strips, is_density_deletion, reduce_density
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from tests.meshes import l_shape, plus_shape, relabelled
from tests.strategies import meshes


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 2), (4, 3), (5, 1)])
def test_grids_reduce_to_one_quad(n, m):
    assert is_isomorphic(reduce_density(grid(n, m)), grid(1, 1))


def test_reduced_meshes_by_hand():
    # a radial strip of a pole disc changes the pole's valence: no density there; an annulus
    # keeps one ring of three quads; the L and plus shapes are already minimal (corners of
    # valence 2 and concave corners of valence 4 on the boundary)
    assert density_strips(pole_disc(6)) == ()
    assert is_isomorphic(reduce_density(annulus(8, 3)), annulus(3, 1))
    assert density_strips(l_shape()) == ()
    assert density_strips(plus_shape()) == ()


def test_one_by_one_grid_has_no_density_strip():
    assert density_strips(grid(1, 1)) == ()
    assert not is_density_deletion(grid(1, 1), delete_strips(grid(1, 1), [0]))


def random_reduction(mesh, rng):
    while True:
        candidates = density_strips(mesh)
        if not candidates:
            return mesh
        mesh = delete_strips(mesh, [rng.choice(candidates)]).mesh


@settings(max_examples=40, deadline=None)
@given(meshes(max_deletions=2), st.integers(0, 10**6))
def test_result_does_not_depend_on_the_order_of_removal(mesh, seed):
    reference = reduce_density(mesh)
    assert is_isomorphic(random_reduction(mesh, random.Random(seed)), reference)
    assert is_isomorphic(reduce_density(relabelled(mesh, seed)), reference)
    assert density_strips(reference) == ()
    assert len(reference.singularities) == len(mesh.singularities)


def test_dense_compas_mesh_reduces_to_the_coarse_one(examples_dir):
    from tests.meshes import compas_example

    dense = compas_example("dense_quad_mesh_british_museum")
    coarse = compas_example("coarse_quad_mesh_british_museum")
    assert is_isomorphic(reduce_density(dense), coarse)
    assert density_strips(coarse) == ()


@settings(max_examples=60, deadline=None)
@given(meshes(max_deletions=3))
def test_local_precheck_never_rejects_a_density_strip(mesh):
    from grammar_evo.grammar.density import _may_be_density

    for s in range(mesh.n_strips):
        if is_density_deletion(mesh, delete_strips(mesh, [s])):
            assert _may_be_density(mesh, s)
