"""Relaxing a mesh with a hole where area-weighted smoothing folds: the untangling.

The test mesh is the 12 m x 6 m rectangle round the courtyard [5, 7] x [1, 5], four coarse
faces, one per side: each courtyard corner is a coarse vertex of two faces on a reflex
(270°) corner of the roof, the case where the smoothing's harmonic extension sends the edge
between the two faces into the courtyard. Expectations are derived by hand: the curves and
their corners, both mirrors of the rectangle, the orientation of every face corner, and the
corner energy's values at simple Jacobians.
"""

from __future__ import annotations

import numpy as np
import pytest

from grammar_evo.geometry.curves import rectangle
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.relax import RelaxConfig, relax
from grammar_evo.geometry.untangle import THETA, corner_energy, corners_of
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.meshes import from_cells

OUTER = rectangle(12.0, 6.0)
HOLE = rectangle(2.0, 4.0, (5.0, 1.0))
HOLE_CORNERS = np.array([(5.0, 1.0), (7.0, 1.0), (7.0, 5.0), (5.0, 5.0)])
TIGHT = RelaxConfig(tolerance=1e-11, iterations=300)


def frame() -> QuadMesh:
    """Four quads from the outer corners to the courtyard's, one per side."""
    outer = [(0, 0), (12, 0), (12, 6), (0, 6)]
    inner = [tuple(c) for c in HOLE_CORNERS]
    faces = [(i, (i + 1) % 4, 4 + (i + 1) % 4, 4 + i) for i in range(4)]
    return QuadMesh([(x, y, 0.0) for x, y in outer + inner], faces)


def drawn_off(dense, seed: int, size: float):
    """``dense`` with its interior vertices moved at random by up to ``size`` (another,
    asymmetric start)."""
    rng = np.random.default_rng(seed)
    xyz = dense.vertices.copy()
    free = ~dense.boundary_mask
    xyz[free, :2] += rng.uniform(-size, size, (int(free.sum()), 2))
    return dense.with_vertices(xyz)


def on_rectangle(xy, lo, hi, tol=1e-9) -> bool:
    inside = np.all((xy >= np.array(lo) - tol) & (xy <= np.array(hi) + tol))
    side = np.isclose(xy, lo, atol=tol) | np.isclose(xy, hi, atol=tol)
    return bool(inside and side.any(axis=1).all())


def corner_turns(xy: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Cross products (faces, 4) of the incoming and outgoing edge at each face corner."""
    p = xy[faces]
    out = np.roll(p, -1, axis=1) - p
    into = p - np.roll(p, 1, axis=1)
    return into[..., 0] * out[..., 1] - into[..., 1] * out[..., 0]


@pytest.fixture(scope="module")
def dense():
    return densify(frame(), 4)


@pytest.fixture(scope="module")
def relaxed(dense):
    return relax(drawn_off(dense, 0, 0.2), OUTER, TIGHT, holes=[HOLE])


def test_the_smoothing_fixed_point_folds_and_is_untangled(dense, relaxed):
    # the smoothing's fixed point folded (else no round of untangling would have run) ...
    assert relaxed.untangled > 0
    assert relaxed.converged
    # ... and now no face folds: every corner of every quad turns counter-clockwise
    xy = relaxed.mesh.vertices[:, :2]
    assert relaxed.inverted.size == 0 and relaxed.concave.size == 0
    turns = corner_turns(xy, dense.faces)
    assert turns.min() > 0


def test_each_loop_stays_on_its_own_curve_a_vertex_on_each_corner(dense, relaxed):
    xy = relaxed.mesh.vertices[:, :2]
    (hole,) = relaxed.holes
    assert on_rectangle(xy[hole.loop], (5.0, 1.0), (7.0, 5.0))
    assert on_rectangle(xy[relaxed.loop], (0.0, 0.0), (12.0, 6.0))
    assert np.array_equal(xy[hole.corners], HOLE_CORNERS)
    # each courtyard corner keeps the coarse vertex drawn there (two faces each)
    coarse_xy = dense.vertices[dense.coarse_vertices, :2]
    for v, corner in zip(hole.corners, HOLE_CORNERS, strict=True):
        (at,) = np.flatnonzero(np.isclose(coarse_xy, corner).all(axis=1))
        assert v == dense.coarse_vertices[at]
    # the sides' vertices slid along them: the hole's long sides are not evenly split
    left = np.sort(xy[hole.loop][np.isclose(xy[hole.loop, 0], 5.0), 1])
    assert np.ptp(np.diff(left)) > 1e-3


def test_the_result_has_both_mirror_symmetries(relaxed):
    # topology, curves and corners are symmetric under x -> 12 - x and y -> 6 - y; the start
    # is not, the result is
    xy = relaxed.mesh.vertices[:, :2]
    for image in (xy * [-1, 1] + [12, 0], xy * [1, -1] + [0, 6]):
        nearest = np.linalg.norm(image[:, None] - xy[None], axis=2).min(axis=1)
        assert nearest.max() <= 1e-7


def test_two_starts_give_the_same_result(dense, relaxed):
    other = relax(drawn_off(dense, 1, 0.3), OUTER, TIGHT, holes=[HOLE])
    assert other.converged and other.untangled > 0
    assert np.abs(other.mesh.vertices - relaxed.mesh.vertices).max() <= 1e-8


def test_one_boundary_and_unfolded_meshes_are_not_untangled():
    # the square [0, 10]² of 5 x 5 cells with the middle one left out: its courtyard corners
    # have three faces each, and the smoothing's fixed point folds nothing there
    cells = [(x, y) for x in range(5) for y in range(5) if (x, y) != (2, 2)]
    mesh = from_cells(cells)
    mesh = mesh.with_vertices(mesh.vertices * [2.0, 2.0, 0.0])
    result = relax(densify(mesh, 2), rectangle(10, 10), TIGHT, holes=[rectangle(2, 2, (4, 4))])
    assert result.untangled == 0 and result.inverted.size == 0
    plain = densify(from_cells([(0, 0), (1, 0), (0, 1), (1, 1)]), 3)
    assert relax(plain, rectangle(2, 2), TIGHT).untangled == 0


def test_corners_left_out_are_those_no_layout_can_make_convex():
    # the L of three unit cells: its vertices of one face are (0, 0), (2, 0), (2, 1), (0, 2),
    # (1, 2); kept: the two corners at (1, 0), the two at (0, 1), the three at (1, 1)
    mesh = from_cells([(0, 0), (1, 0), (0, 1)])
    corners = corners_of(np.array(mesh.faces), np.zeros(3, bool), np.ones(8, bool))
    kept = sorted(tuple(mesh.vertices[v, :2].astype(int)) for v in corners.centre)
    assert kept == [(0, 1), (0, 1), (1, 0), (1, 0), (1, 1), (1, 1), (1, 1)]
    # an interior vertex of two faces lies on the line between them: marked interior, the
    # vertices of two faces are left out too, and only the three corners at (1, 1) stay
    interior = np.zeros(8, bool)
    assert corners_of(np.array(mesh.faces), np.zeros(3, bool), interior).centre.size == 3


def test_the_corner_energy_by_hand():
    # a square corner of the reference size: |J|² = 2, det = 1, χ(1) = 1 up to ε²: f = 2, a
    # stationary point (the conformal and the size terms are both least there)
    value, grad, _ = corner_energy(np.eye(2)[None], 1e-10, False)
    assert value[0] == pytest.approx(2.0, abs=1e-12)
    assert np.abs(grad).max() <= 1e-12
    # twice the size: |J|² = 8, det = 4: (1 - θ) 8 / 4 + θ (16 + 1) / 4
    value, _, _ = corner_energy(2.0 * np.eye(2)[None], 1e-10, False)
    assert value[0] == pytest.approx(2.0 * (1 - THETA) + 17.0 * THETA / 4.0, rel=1e-12)
    # a reversed corner: χ(-1) = ε² / (2 (sqrt(1 + ε²) + 1)) ~ ε² / 4, a barrier as ε -> 0
    reversed_ = np.diag([1.0, -1.0])[None]
    for eps in (1e-2, 1e-4):
        value, _, _ = corner_energy(reversed_, eps, False)
        chi = eps**2 / (2.0 * (np.sqrt(1.0 + eps**2) + 1.0))
        assert value[0] == pytest.approx(((1 - THETA) * 2.0 + THETA * 2.0) / chi, rel=1e-9)
