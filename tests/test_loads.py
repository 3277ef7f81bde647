"""A point load shared among the nodes of the face it falls on (bilinear shape functions)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.loads import point_load_shares

RECTANGLE = DenseMesh.from_polygons(
    [[1, 2, 0], [4, 2, 0.5], [4, 4, 1.0], [1, 4, 0.2]], [[0, 1, 2, 3]]
)


def by_node(nodes, weights, n):
    out = np.zeros(n)
    out[nodes] = weights
    return out


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_rectangle_shares_are_the_bilinear_weights(s, t):
    # on the 3 × 2 rectangle from (1, 2) the parameters are (x - 1) / 3 and (y - 2) / 2
    p = (1 + 3 * s, 2 + 2 * t)
    nodes, weights = point_load_shares(RECTANGLE, p)
    expected = np.array([(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t])
    # shares below 1e-9 are dropped and the rest renormalised: equal within a few 1e-9
    assert np.allclose(by_node(nodes, weights, 4), expected, atol=5e-9)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, 0.95), st.floats(0.05, 0.95))
def test_shares_add_up_and_reproduce_the_point_on_a_general_quad(a, b):
    quad = DenseMesh.from_polygons(
        [[0, 0, 0], [5, 0.5, 1], [4.2, 3.8, 0], [-0.4, 3, 2]], [[0, 1, 2, 3]]
    )
    # a point inside: a convex combination of the corners
    w = np.array([(1 - a) * (1 - b), a * (1 - b), a * b, (1 - a) * b])
    p = w @ quad.vertices[:, :2]
    nodes, weights = point_load_shares(quad, p)
    assert weights.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(weights >= 0)
    assert np.allclose(weights @ quad.vertices[nodes, :2], p, atol=1e-9)


def test_a_load_on_a_node_goes_to_that_node():
    # a 2 × 2 patch of unit squares: the centre node 4 is in all four faces
    xy = [(x, y, 0.0) for y in range(3) for x in range(3)]
    mesh = DenseMesh.from_polygons(xy, [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])
    nodes, weights = point_load_shares(mesh, (1.0, 1.0))
    assert nodes.tolist() == [4] and weights.tolist() == [1.0]
    # on an edge midpoint: half to each end
    nodes, weights = point_load_shares(mesh, (1.5, 1.0))
    assert sorted(zip(nodes.tolist(), weights.tolist(), strict=True)) == [(4, 0.5), (5, 0.5)]


def test_triangle_shares_are_barycentric():
    tri = DenseMesh.from_polygons([[0, 0, 0], [4, 0, 0], [0, 2, 0]], [[0, 1, 2]])
    nodes, weights = point_load_shares(tri, (1.0, 0.5))
    # (1, 0.5) = 0.5 a + 0.25 b + 0.25 c
    assert np.allclose(by_node(nodes, weights, 3), [0.5, 0.25, 0.25])


def test_a_point_off_the_mesh_is_an_error():
    with pytest.raises(GeometryError, match="lies on no face"):
        point_load_shares(RECTANGLE, (10.0, 10.0))
