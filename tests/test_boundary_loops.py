"""The one walk along boundary loops and the one choice of the outer loop, for coarse and dense
meshes; expected values derived by hand."""

import numpy as np
import pytest

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.boundary import outer_loop
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify
from grammar_evo.mesh.embedding import largest_loop, outer_boundary
from grammar_evo.mesh.primitives import annulus, grid
from grammar_evo.mesh.quadmesh import QuadMesh, successor_loops


def test_cycles_start_at_their_least_element_in_order():
    assert successor_loops({7: 5, 5: 9, 9: 7, 4: 2, 2: 8, 8: 4}) == ((2, 8, 4), (5, 9, 7))
    assert successor_loops({}) == ()


def test_a_successor_outside_the_keys_is_a_key_error():
    with pytest.raises(KeyError):
        successor_loops({0: 1, 1: 2})


def test_annulus_loops_and_its_outer_loop():
    a = annulus(4, 1)  # inner square 0-3 at radius 1 (area 2), outer 4-7 at radius 2 (area 8)
    # faces run counter-clockwise, so the outer loop does and the hole runs clockwise
    assert a.boundaries == ((0, 3, 2, 1), (4, 5, 6, 7))
    index, area = largest_loop(a.vertices, a.boundaries)
    assert index == 1 and area == pytest.approx(8.0)
    assert largest_loop(a.vertices, a.boundaries[:1])[1] == pytest.approx(-2.0)
    assert outer_boundary(a) == (4, 5, 6, 7)


def test_the_dense_walk_is_the_coarse_one():
    dense = densify(annulus(5, 2), 2)
    assert len(dense.boundary_loops) == 2
    loop = outer_loop(dense)
    coarse_outer = set(dense.coarse_vertices[[10, 11, 12, 13, 14]].tolist())
    assert coarse_outer <= set(loop.tolist()) and len(loop) == 10
    assert largest_loop(dense.vertices, [loop])[1] > 0


def test_a_clockwise_outer_loop_is_reversed():
    g = grid(1, 1)  # corners 0 (0, 0), 1 (0, 1), 2 (1, 0), 3 (1, 1); face (0, 2, 3, 1)
    mirrored = QuadMesh(g.vertices * [-1.0, 1.0, 1.0], g.faces)  # faces now clockwise
    dense = DenseMesh(mirrored.vertices, np.array(mirrored.faces))
    assert dense.boundary_loops[0].tolist() == [0, 2, 3, 1]
    assert outer_loop(dense).tolist() == [1, 3, 2, 0]


def test_no_boundary_is_refused():
    with pytest.raises(ValueError, match="no loop"):
        largest_loop(np.zeros((0, 3)), [])
    closed = DenseMesh(np.eye(4, 3), np.array([(0, 1, 2, 2), (0, 2, 1, 1)]))
    assert closed.boundary_loops == ()
    with pytest.raises(GeometryError, match="no boundary"):
        outer_loop(closed)
