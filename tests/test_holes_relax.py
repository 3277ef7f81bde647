"""The relaxation of a mesh with a hole: each boundary loop slides on its own curve, a coarse
vertex held on each corner of it, to the fixed point of area-weighted smoothing.

The test mesh is the 10 m square cut into 6 x 5 uneven cells with two left out: a
courtyard [4, 6]² whose corners are coarse vertices of three faces each. Expectations are
derived by hand: the loops' curves, the corner points, the square's mirror symmetry, and the
fixed-point condition itself (each free vertex at the area-weighted mean of its faces'
centroids; on a side, no tangential pull), evaluated here from the relaxed coordinates.
"""

from __future__ import annotations

import numpy as np
import pytest

from grammar_evo.errors import GeometryError
from grammar_evo.evaluators.reasons import reason_class
from grammar_evo.geometry.curves import Polygon, square
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.holes import inner_loops, match_holes
from grammar_evo.geometry.relax import RelaxConfig, relax
from tests.meshes import from_cells

OUTER = square(10.0)
HOLE = square(2.0, (4.0, 4.0))
HOLE_CORNERS = np.array([(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)])
TIGHT = RelaxConfig(tolerance=1e-11, iterations=300)
ON_CURVE = 1e-9  # m: the loops are put on their polylines exactly, up to rounding


GRID_X = np.array([0.0, 1.5, 4.0, 4.7, 6.0, 8.5, 10.0])
GRID_Y = np.array([0.0, 1.5, 4.0, 6.0, 8.5, 10.0])
"""Uneven grid lines, so that the drawn grid is not the fixed point; the line at x = 4.7
crosses the courtyard's bottom and top sides at coarse vertices, which have to slide."""


def courtyard():
    """The cells between the grid lines round the courtyard [4, 6]² (cells (2, 2) and (3, 2)
    left out): 6 x 5 cells, a topology symmetric under both mirrors of the square."""
    cells = [(x, y) for x in range(6) for y in range(5) if (x, y) not in ((2, 2), (3, 2))]
    mesh = from_cells(cells)
    i, j = mesh.vertices[:, :2].astype(int).T
    return mesh.with_vertices(np.column_stack([GRID_X[i], GRID_Y[j], np.zeros(mesh.n_vertices)]))


def drawn_off(dense: DenseMesh, seed: int, size: float) -> DenseMesh:
    """``dense`` with every vertex but the eight courtyard and outer corner ones moved at
    random by up to ``size`` in x and y (another start, the hole's sides drawn off its
    curve)."""
    rng = np.random.default_rng(seed)
    xyz = dense.vertices.copy()
    corners = np.concatenate([HOLE_CORNERS, [(0, 0), (10, 0), (10, 10), (0, 10)]])
    keep = np.isclose(xyz[:, None, :2], corners[None]).all(axis=2).any(axis=1)
    xyz[~keep, :2] += rng.uniform(-size, size, (int((~keep).sum()), 2))
    return dense.with_vertices(xyz)


def distance_to_square(xy: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Distance of each point to the outline of the square [lo, hi]², by hand: to the nearest
    side line when the point lies within the square's band, else to the nearest corner."""
    x, y = xy[:, 0], xy[:, 1]
    cx, cy = np.clip(x, lo, hi), np.clip(y, lo, hi)
    outside = (x < lo) | (x > hi) | (y < lo) | (y > hi)
    inner = np.minimum.reduce([x - lo, hi - x, y - lo, hi - y])
    return np.where(outside, np.hypot(x - cx, y - cy), inner)


def signed_areas(xy: np.ndarray, faces: np.ndarray) -> np.ndarray:
    p = xy[faces]
    q = np.roll(p, -1, axis=1)
    return 0.5 * np.sum(p[..., 0] * q[..., 1] - q[..., 0] * p[..., 1], axis=1)


def pull(xy: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Move of each vertex to the area-weighted mean of its faces' vertex centroids."""
    area = np.abs(signed_areas(xy, faces))
    total = np.zeros(len(xy))
    moment = np.zeros((len(xy), 2))
    for f, a in zip(faces, area, strict=True):
        distinct = list(dict.fromkeys(f.tolist()))
        centroid = xy[distinct].mean(axis=0)
        for v in distinct:
            total[v] += a
            moment[v] += a * centroid
    return moment / total[:, None] - xy


@pytest.fixture(scope="module")
def dense():
    return densify(courtyard(), 3)


@pytest.fixture(scope="module")
def relaxed(dense):
    return relax(drawn_off(dense, 0, 0.25), OUTER, TIGHT, holes=[HOLE])


def test_each_loop_lies_on_its_own_curve(dense, relaxed):
    assert relaxed.converged
    xy = relaxed.mesh.vertices[:, :2]
    (hole,) = relaxed.holes
    assert distance_to_square(xy[hole.loop], 4.0, 6.0).max() <= ON_CURVE
    assert distance_to_square(xy[relaxed.loop], 0.0, 10.0).max() <= ON_CURVE
    # the start had the hole's sides 0.25 m off: they came back onto the courtyard's sides
    start = drawn_off(dense, 0, 0.25).vertices[hole.loop, :2]
    assert distance_to_square(start, 4.0, 6.0).max() > 0.05


def test_courtyard_corners_are_held_by_its_corner_vertices(dense, relaxed):
    (hole,) = relaxed.holes
    xy = relaxed.mesh.vertices[:, :2]
    # the curve's corners in its order from (4, 4), each on the coarse vertex drawn there
    assert np.array_equal(xy[hole.corners], HOLE_CORNERS)
    coarse_xy = dense.vertices[dense.coarse_vertices, :2]
    drawn_at = [int(np.flatnonzero(np.isclose(coarse_xy, c).all(axis=1))[0]) for c in HOLE_CORNERS]
    assert hole.corners.tolist() == dense.coarse_vertices[drawn_at].tolist()


def test_no_face_folds(dense, relaxed):
    xy = relaxed.mesh.vertices[:, :2]
    area = signed_areas(xy, dense.faces)
    assert relaxed.inverted.size == 0
    # every face keeps its orientation, none thinner than a tenth of the mean
    assert area.min() > 0.1 * area.mean()


def test_the_result_is_the_smoothing_fixed_point(dense, relaxed):
    xy = relaxed.mesh.vertices[:, :2]
    move = pull(xy, dense.faces)
    interior = ~dense.boundary_mask
    assert np.abs(move[interior]).max() <= 1e-6
    (hole,) = relaxed.holes
    sliding = np.setdiff1d(hole.loop, hole.corners)
    # a vertex on a side of the courtyard feels no pull along that side
    on_vertical = np.isclose(xy[sliding, 0], 4.0) | np.isclose(xy[sliding, 0], 6.0)
    along = np.where(on_vertical, move[sliding, 1], move[sliding, 0])
    assert np.abs(along).max() <= 1e-6
    # ... and some pull across it (the hole is not a free vertex: it is held on its curve)
    across = np.where(on_vertical, move[sliding, 0], move[sliding, 1])
    assert np.abs(across).max() > 1e-3


def test_the_fixed_point_has_the_square_symmetry(dense, relaxed):
    # topology, curves and corners are symmetric under both mirrors of the square: so is the
    # (unique) fixed point, whatever the drawing
    xy = relaxed.mesh.vertices[:, :2]
    for image in (np.column_stack([10.0 - xy[:, 0], xy[:, 1]]), xy * [1, -1] + [0, 10]):
        nearest = np.linalg.norm(image[:, None] - xy[None], axis=2).min(axis=1)
        assert nearest.max() <= 1e-7
    # so the coarse vertices drawn at x = 4.7 on the courtyard's sides slid to their middles
    coarse = dense.coarse_vertices
    drawn = dense.vertices[coarse, :2]
    on_sides = coarse[np.isclose(drawn[:, 0], 4.7) & np.isclose(np.abs(drawn[:, 1] - 5), 1)]
    assert np.abs(xy[on_sides] - [(5.0, 4.0), (5.0, 6.0)]).max() <= 1e-7


def test_two_starts_reach_the_same_fixed_point(dense, relaxed):
    other = relax(drawn_off(dense, 1, 0.3), OUTER, TIGHT, holes=[HOLE])
    assert other.converged
    a, b = relaxed.mesh.vertices, other.mesh.vertices
    # both stop within 1e-11 x 40 m of the fixed point: a few 1e-10 apart at most
    assert np.abs(a - b).max() <= 1e-8


def test_without_hole_curves_the_hole_stays_where_it_is_drawn(dense):
    start = drawn_off(dense, 0, 0.25)
    result = relax(start, OUTER, TIGHT)
    loop = inner_loops(start)[0]
    assert result.holes == ()
    assert np.array_equal(result.mesh.vertices[loop, :2], start.vertices[loop, :2])


def test_a_hole_with_fewer_coarse_vertices_than_corners_is_refused(dense):
    # an octagon round the courtyard: eight corners for its six coarse vertices
    octagon = Polygon(
        ((4.5, 4), (5.5, 4), (6, 4.5), (6, 5.5), (5.5, 6), (4.5, 6), (4, 5.5), (4, 4.5))
    )
    # named by the mean of its drawn vertices, (88.2 / 18, 5) = (4.9, 5)
    with pytest.raises(
        GeometryError, match=r"inner boundary about \(4.9, 5\) has 6 coarse vertices for the 8 "
    ) as err:
        relax(dense, OUTER, holes=[octagon])
    assert reason_class(f"relax: {err.value}") == "place-corners"


def test_holes_are_matched_to_their_curves_by_place(dense):
    left, right = square(1.0, (1.0, 1.0)), HOLE
    ((loop, curve),) = match_holes(dense, [right])
    assert curve is right and distance_to_square(dense.vertices[loop, :2], 4, 6).max() < 1e-12
    with pytest.raises(GeometryError, match="1 inner boundaries, the plan 2 holes"):
        match_holes(dense, [left, right])


def test_a_pinned_vertex_of_the_courtyard_stays_where_it_is_placed(dense):
    # pin = "boundary" holds the coarse vertices where they are put on their curves: the one
    # drawn at (4.7, 4) on the courtyard's side stays there instead of sliding to (5, 4)
    coarse = dense.coarse_vertices
    drawn = dense.vertices[coarse, :2]
    (v,) = coarse[np.isclose(drawn, (4.7, 4.0)).all(axis=1)]
    result = relax(dense, OUTER, TIGHT, pinned=[v], holes=[HOLE])
    assert result.converged and result.inverted.size == 0
    assert np.allclose(result.mesh.vertices[v, :2], (4.7, 4.0), atol=1e-12)
    with pytest.raises(GeometryError, match="pinned vertex .* is not on the boundary"):
        relax(dense, OUTER, pinned=[int(np.flatnonzero(~dense.boundary_mask)[0])], holes=[HOLE])
