"""Panel metrics by hand on single faces, tributary areas, and planarisation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.geometry.areas import face_areas, tributary_areas
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.metrics import (
    area_weighted_mean,
    corner_angles,
    edge_length_disparity,
    face_curvatures,
    face_skewnesses,
    panel_metrics,
)
from grammar_evo.geometry.planarise import PlanariseConfig, planarise, quad_planes
from grammar_evo.geometry.surface import pillow_patch
from grammar_evo.mesh.primitives import grid

QUAD = np.array([[0, 1, 2, 3]])
TRIANGLE = np.array([[0, 1, 2, 2]])


def test_planar_square():
    sq = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], dtype=float)
    assert face_curvatures(sq, QUAD) == pytest.approx([0.0])
    assert face_skewnesses(sq, QUAD) == pytest.approx([0.0])
    assert np.allclose(corner_angles(sq, QUAD), 90.0)


def test_rhombus_with_sixty_degree_corners():
    c, s = np.cos(np.pi / 3), np.sin(np.pi / 3)
    rh = np.array([[0, 0, 0], [1, 0, 0], [1 + c, s, 0], [c, s, 0]])
    assert np.allclose(corner_angles(rh, QUAD), [[60, 120, 60, 120]])
    # max((120 - 90) / 90, (90 - 60) / 90) = 1/3
    assert face_skewnesses(rh, QUAD) == pytest.approx([1 / 3])
    assert face_curvatures(rh, QUAD) == pytest.approx([0.0], abs=1e-15)


def test_twisted_quad_diagonal_distance():
    # the diagonals 0-2 (at z = 0) and 1-3 (at z = t) cross in plan at the centre: dL = t
    t = 0.3
    tw = np.array([[0, 0, 0], [1, 0, t], [1, 1, 0], [0, 1, t]], dtype=float)
    # C = 2 dL / (L1 + L2) = 2 t / (2 √2)
    assert face_curvatures(tw, QUAD) == pytest.approx([t / np.sqrt(2)])
    # a general skew pair: diagonals (0,0,0)-(1,1,h) and (1,0,0)-(0,1,0) are at distance
    # h / sqrt(2 h² + 4) (their common normal is (-h, -h, 2))
    h = 0.5
    sk = np.array([[0, 0, 0], [1, 0, 0], [1, 1, h], [0, 1, 0]])
    dl = h / np.sqrt(2 * h * h + 4)
    assert face_curvatures(sk, QUAD) == pytest.approx([2 * dl / (np.sqrt(2 + h * h)
                                                                 + np.sqrt(2))])


def test_triangles_at_poles():
    right = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    assert face_curvatures(right, TRIANGLE) == pytest.approx([0.0])
    assert np.allclose(corner_angles(right, TRIANGLE)[0, :3], [90, 45, 45])
    # against 60°: max((90 - 60) / 120, (60 - 45) / 60) = 1/4
    assert face_skewnesses(right, TRIANGLE) == pytest.approx([0.25])
    equilateral = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0]])
    assert face_skewnesses(equilateral, TRIANGLE) == pytest.approx([0.0], abs=1e-12)


def test_area_weighted_panel_metrics():
    # a unit square (S = 0) beside a 2-wide 60° rhombus (S = 1/3, area 2 · 2 sin 60°)
    c, s = np.cos(np.pi / 3), np.sin(np.pi / 3)
    xyz = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                    [3, 0, 0], [5, 0, 0], [5 + 2 * c, 2 * s, 0], [3 + 2 * c, 2 * s, 0]])
    faces = np.array([[0, 1, 2, 3], [4, 5, 6, 7]])
    a = 4 * s
    assert face_areas(xyz, faces) == pytest.approx([1.0, a])
    assert panel_metrics(xyz, faces)["S"] == pytest.approx(a / (1 + a) / 3)
    assert area_weighted_mean(np.array([1.0, 3.0]), np.array([1.0, 3.0])) == pytest.approx(2.5)
    with pytest.raises(ValueError, match="positive total area"):
        area_weighted_mean(np.array([1.0]), np.array([0.0]))


def test_edge_length_disparity_by_hand():
    rect = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], dtype=float)
    edges = np.array([[0, 1], [1, 2], [2, 3], [0, 3]])
    assert edge_length_disparity(rect, edges) == pytest.approx((2 - 1) / 6)


def test_tributary_areas():
    # a parallelogram: a quarter each; a triangle: a third each
    pg = np.array([[0, 0, 0], [2, 0, 0], [3, 1, 0], [1, 1, 0]], dtype=float)
    assert tributary_areas(pg, QUAD) == pytest.approx([0.5] * 4)
    tri = np.array([[0, 0, 0], [3, 0, 0], [0, 2, 0]], dtype=float)
    assert tributary_areas(tri, TRIANGLE) == pytest.approx([1.0] * 3)
    # lifted onto the pillow, the 3D shares exceed the projected ones and add up to the area
    lifted = pillow_patch().lift(densify(grid(2, 2, (10.0, 10.0)), 5))
    full = tributary_areas(lifted.vertices, lifted.faces)
    plan = tributary_areas(lifted.vertices, lifted.faces, projected=True)
    assert plan.sum() == pytest.approx(100.0)
    assert np.all(full >= plan - 1e-12) and full.sum() > 100.0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=12, max_size=12))
def test_quad_planes_match_an_eigendecomposition(values):
    p = np.array(values).reshape(1, 4, 3) + np.array([[0, 0, 0], [3, 0, 0], [3, 3, 0],
                                                      [0, 3, 0]])
    centroid, normal = quad_planes(p)
    d = p[0] - p[0].mean(axis=0)
    w, v = np.linalg.eigh(d.T @ d)
    assert np.allclose(centroid[0], p[0].mean(axis=0))
    if w[1] - w[0] > 1e-6 * w[2]:
        assert abs(abs(normal[0] @ v[:, 0]) - 1.0) < 1e-8


def test_planarising_a_single_twisted_quad():
    t = 0.2
    tw = DenseMesh.from_polygons([[0, 0, 0], [1, 0, t], [1, 1, 0], [0, 1, t]], [[0, 1, 2, 3]])
    result = planarise(tw, PlanariseConfig(fix_boundary=False))
    # its best-fit plane is z = t/2: every vertex moves t/2 onto it, in one iteration
    assert result.iterations == 1 and result.converged
    assert np.allclose(result.mesh.vertices[:, 2], t / 2)
    assert result.deviation == pytest.approx(t / 2)
    # with the boundary fixed (all four vertices) nothing moves
    held = planarise(tw)
    assert held.deviation == 0.0 and not held.converged and held.planarity == pytest.approx(t / 2)


def test_planarisation_flattens_the_panels_of_a_dome():
    # a spherical cap over a square grid (a paraboloid would give planar quads)
    mesh = densify(grid(3, 3, (10.0, 10.0)), 4)
    xy = mesh.vertices[:, :2] - 5.0
    dome = mesh.with_vertices(np.column_stack([mesh.vertices[:, :2],
                                               np.sqrt(100.0 - (xy ** 2).sum(axis=1))]))
    before = face_curvatures(dome.vertices, dome.faces)
    free = planarise(dome, PlanariseConfig(iterations=300, tolerance=0.0, fix_boundary=False))
    assert face_curvatures(free.mesh.vertices, free.mesh.faces).max() < 0.2 * before.max()
    # with the boundary held, its corner panels (three held vertices) stay warped, but the
    # panels still flatten and the boundary does not move
    result = planarise(dome, PlanariseConfig(iterations=200, tolerance=0.0))
    after = face_curvatures(result.mesh.vertices, result.mesh.faces)
    assert after.mean() < before.mean() and after.max() < 0.8 * before.max()
    assert np.allclose(result.mesh.vertices[dome.boundary_mask],
                       dome.vertices[dome.boundary_mask])
    moved = np.linalg.norm(result.mesh.vertices - dome.vertices, axis=1)
    assert result.deviation == pytest.approx(moved.mean())
    # a budget of zero iterations reports the planarity and moves nothing
    idle = planarise(dome, PlanariseConfig(iterations=0))
    assert idle.deviation == 0.0 and idle.planarity > 0.0
