"""Boundary curves, plan relaxation and the pillow surface."""

from __future__ import annotations

import numpy as np
import pytest

from grammar_evo.errors import ConfigError, GeometryError
from grammar_evo.geometry.areas import signed_plan_areas
from grammar_evo.geometry.boundary import place_boundary
from grammar_evo.geometry.curves import Ellipse, Polygon, square
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.relax import RelaxConfig, orientation_defects, relax
from grammar_evo.geometry.smoothing import SmoothingSystem
from grammar_evo.geometry.surface import BezierPatch, pillow_patch
from grammar_evo.mesh.primitives import grid, pole_disc

ELLIPSE = Ellipse(7.5, 5.0)


def centred_grid(nx: int, ny: int):
    mesh = grid(nx, ny, (15.0, 10.0))
    return mesh.with_vertices(mesh.vertices - [7.5, 5.0, 0.0])


def shifted_disc(k: int, radius: float, centre=(5.0, 5.0), turn: float = 0.0):
    mesh = pole_disc(k, radius)
    c, s = np.cos(turn), np.sin(turn)
    xy = mesh.vertices[:, :2] @ np.array([[c, s], [-s, c]])
    return mesh.with_vertices(np.column_stack([xy + centre, np.zeros(mesh.n_vertices)]))


# ---------------------------------------------------------------- curves
def test_ellipse_length_and_projection():
    # Ramanujan's second approximation is accurate to ~1e-9 relative for this ellipse
    a, b = 7.5, 5.0
    h = ((a - b) / (a + b)) ** 2
    ramanujan = np.pi * (a + b) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h)))
    assert ELLIPSE.length == pytest.approx(ramanujan, rel=1e-8)
    s = np.linspace(0, ELLIPSE.length, 37, endpoint=False)
    p = ELLIPSE.point(s)
    assert np.allclose((p[:, 0] / a) ** 2 + (p[:, 1] / b) ** 2, 1.0)
    back = ELLIPSE.project(p * 1.1)  # radially outside: the closest point is near
    assert np.all(
        np.linalg.norm(ELLIPSE.point(back) - p * 1.1, axis=1)
        <= np.linalg.norm(p * 0.1, axis=1) + 1e-12
    )
    assert np.allclose(ELLIPSE.project(p), s, atol=1e-6)
    # points anywhere go to their nearest point (brute force over 200 000 samples)
    points = np.array([[0.3, 0.1], [-0.2, -0.1], [9.0, 4.0], [-1.0, 6.5]])
    dense = ELLIPSE.point(np.linspace(0, ELLIPSE.length, 200_000, endpoint=False))
    best = np.linalg.norm(points[:, None] - dense[None], axis=2).min(axis=1)
    found = np.linalg.norm(ELLIPSE.point(ELLIPSE.project(points)) - points, axis=1)
    assert np.allclose(found, best, atol=1e-6)
    t = ELLIPSE.tangent(np.array([0.0]))
    assert np.allclose(t, [[0.0, 1.0]])


def test_square_corners_and_points():
    sq = square(10.0)
    assert sq.length == 40.0
    assert np.allclose(sq.corners, [0, 10, 20, 30])
    assert np.allclose(sq.point(np.array([5.0, 15.0, 45.0])), [[5, 0], [10, 5], [5, 0]])
    assert np.allclose(sq.project(np.array([[3.0, -1.0], [11.0, 7.0]])), [3.0, 17.0])
    assert np.allclose(sq.tangent(np.array([12.0])), [[0.0, 1.0]])


def test_curve_validation():
    with pytest.raises(ConfigError, match="counter-clockwise"):
        Polygon(((0, 0), (0, 1), (1, 1), (1, 0)))
    with pytest.raises(ConfigError, match="coincide"):
        Polygon(((0, 0), (0, 0), (1, 1)))
    with pytest.raises(ConfigError, match="semi-axes"):
        Ellipse(-1.0, 2.0)
    smooth = Polygon(
        tuple((np.cos(t), np.sin(t)) for t in np.linspace(0, 2 * np.pi, 64, endpoint=False))
    )
    assert smooth.corners.size == 0


# ---------------------------------------------------------------- relaxation
def reference_smoothing(dense: DenseMesh, pinned, sweeps: int) -> np.ndarray:
    """An independent implementation of area-weighted Laplacian smoothing: plain damped
    Jacobi sweeps, every vertex moved half-way to the area-weighted mean of its face
    centroids, boundary vertices moved along the curve tangent and put back on the curve,
    ``pinned`` ones held, from the initial boundary placement."""
    xy = dense.vertices[:, :2].copy()
    loop, params, _ = place_boundary(dense, ELLIPSE)
    xy[loop] = ELLIPSE.point(params)
    polygons = dense.polygons()
    corner_face = np.array([i for i, f in enumerate(polygons) for _ in f])
    corner_vertex = np.array([v for f in polygons for v in f])
    size = np.array([len(f) for f in polygons], dtype=float)
    sliding = np.array([k for k, v in enumerate(loop) if v not in pinned])
    held = np.zeros(len(xy), dtype=bool)
    held[loop] = True
    for _ in range(sweeps):
        cent = np.zeros((len(polygons), 2))
        np.add.at(cent, corner_face, xy[corner_vertex])
        cent /= size[:, None]
        p = xy[dense.faces]
        area = 0.5 * np.abs(
            (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 3, 1] - p[:, 1, 1])
            - (p[:, 2, 1] - p[:, 0, 1]) * (p[:, 3, 0] - p[:, 1, 0])
        )
        num, den = np.zeros_like(xy), np.zeros(len(xy))
        np.add.at(num, corner_vertex, area[corner_face, None] * cent[corner_face])
        np.add.at(den, corner_vertex, area[corner_face])
        step = 0.5 * (num / den[:, None] - xy)
        tangent = ELLIPSE.tangent(params[sliding])
        params[sliding] += np.sum(step[loop[sliding]] * tangent, axis=1)
        xy[~held] += step[~held]
        xy[loop[sliding]] = ELLIPSE.point(params[sliding])
    return xy


@pytest.mark.parametrize("case", ["dense ones slide", "none slides", "no interior"])
def test_joint_step_solves_the_dense_frozen_area_equations(case):
    # the energy E = Σ_pairs w |x_a - x_b|² / 2 assembled densely from the corner pairs, its
    # minimiser over the free vertices and the sliding vertices' tangential shifts solved by
    # numpy: the joint step must be that minimiser (also with no sliding vertex, and with
    # every vertex on the boundary, all sliding)
    if case == "no interior":
        dense = densify(centred_grid(2, 1), 1)
    else:
        dense = densify(centred_grid(2, 2), 3)
    rng = np.random.default_rng(3)
    xy = dense.vertices[:, :2] + 0.2 * rng.standard_normal((dense.n_vertices, 2))
    loop = dense.boundary_vertices
    sliding = np.array([v for v in loop if v not in dense.coarse_vertices], dtype=np.int64)
    if case != "dense ones slide":
        sliding = np.zeros(0, dtype=np.int64) if case == "none slides" else loop
    system = SmoothingSystem(dense, sliding)
    w = system.weights(xy)
    n, nf, ns = dense.n_vertices, system.free.size, sliding.size
    lap = np.zeros((n, n))
    a, b = system.pair_a, system.pair_b
    np.add.at(lap, (a, a), w)
    np.add.at(lap, (b, b), w)
    np.add.at(lap, (a, b), -w)
    np.add.at(lap, (b, a), -w)
    angle = rng.uniform(0, 2 * np.pi, ns)
    tangents = np.column_stack([np.cos(angle), np.sin(angle)])
    # plan coordinates (x of all, then y of all) as a linear map of the unknowns
    basis = np.zeros((2 * n, 2 * nf + ns))
    basis[system.free, np.arange(nf)] = 1.0
    basis[n + system.free, nf + np.arange(nf)] = 1.0
    basis[sliding, 2 * nf + np.arange(ns)] = tangents[:, 0]
    basis[n + sliding, 2 * nf + np.arange(ns)] = tangents[:, 1]
    hessian = np.kron(np.eye(2), lap)
    gradient = (lap @ xy).T.reshape(-1)
    expected = np.linalg.solve(basis.T @ hessian @ basis, -basis.T @ gradient)
    interior = system.interior_factor(w)
    move, shift = system.coupled_step(
        lap @ xy, tangents, interior, system.coupled_factor(w, tangents, interior)
    )
    np.testing.assert_allclose(move[:, 0], expected[:nf], atol=1e-8)
    np.testing.assert_allclose(move[:, 1], expected[nf : 2 * nf], atol=1e-8)
    np.testing.assert_allclose(shift, expected[2 * nf :], atol=1e-8)


@pytest.mark.slow
def test_relaxation_reaches_the_smoothing_fixed_point():
    # one coarse vertex pinned: with the whole loop free to slide, a symmetric placement can
    # sit on an unstable equilibrium that Jacobi sweeps drift away from
    dense = densify(shifted_disc(5, 3.0, centre=(0.5, -0.3), turn=0.2), 3)
    relaxed = relax(dense, ELLIPSE, RelaxConfig(tolerance=1e-10, iterations=200), pinned=[1])
    assert relaxed.converged
    reference = reference_smoothing(dense, {1}, sweeps=3000)
    assert np.abs(relaxed.mesh.vertices[:, :2] - reference).max() < 1e-6


def test_relaxation_fixed_point_conditions():
    dense = densify(centred_grid(3, 3), 5)
    result = relax(dense, ELLIPSE, RelaxConfig(tolerance=1e-10, iterations=100))
    assert result.converged and result.inverted.size == 0 and result.concave.size == 0
    xy = result.mesh.vertices[:, :2]
    p = xy[result.mesh.faces]
    area = np.abs(signed_plan_areas(xy, result.mesh.faces))
    cent = np.where(result.mesh.is_triangle[:, None], p[:, :3].mean(1), p.mean(1))
    for v in np.flatnonzero(~dense.boundary_mask)[::7]:
        fs = np.flatnonzero((result.mesh.faces == v).any(axis=1))
        target = (area[fs, None] * cent[fs]).sum(0) / area[fs].sum()
        assert np.allclose(xy[v], target, atol=1e-7)
    # the boundary lies on the ellipse
    b = xy[dense.boundary_vertices]
    assert np.allclose((b[:, 0] / 7.5) ** 2 + (b[:, 1] / 5.0) ** 2, 1.0)


def test_symmetric_design_relaxes_symmetrically():
    dense = densify(centred_grid(2, 2), 6)
    xy = relax(dense, ELLIPSE, RelaxConfig(tolerance=1e-10, iterations=100)).mesh.vertices
    mirrored = xy * [-1.0, 1.0, 1.0]
    # every vertex has a mirror image among the vertices
    gap = np.linalg.norm(mirrored[:, None, :2] - xy[None, :, :2], axis=2).min(axis=1)
    assert gap.max() < 1e-6


def test_square_corners_are_pinned_and_sides_kept():
    mesh = grid(3, 3, (10.0, 10.0))
    # move the vertices off the square: they are projected back
    rng = np.random.default_rng(1)
    mesh = mesh.with_vertices(
        mesh.vertices + rng.uniform(-0.3, 0.3, mesh.vertices.shape) * [1, 1, 0]
    )
    dense = densify(mesh, 4)
    result = relax(dense, square(10.0))
    xy = result.mesh.vertices[:, :2]
    assert np.allclose(np.sort(xy[result.corners], axis=0), [[0, 0], [0, 0], [10, 10], [10, 10]])
    b = xy[dense.boundary_vertices]
    on_side = np.isclose(b, 0.0, atol=1e-9) | np.isclose(b, 10.0, atol=1e-9)
    assert on_side.any(axis=1).all()
    assert result.inverted.size == 0


def test_explicit_corner_vertices():
    mesh = grid(2, 2, (10.0, 10.0))  # corners are coarse vertices 0, 6, 8, 2
    dense = densify(mesh, 3)
    result = relax(dense, square(10.0), RelaxConfig(corner_vertices=(0, 6, 8, 2)))
    assert result.corners.tolist() == [0, 6, 8, 2]
    with pytest.raises(GeometryError, match="not a coarse vertex of the outer boundary"):
        relax(dense, square(10.0), RelaxConfig(corner_vertices=(0, 6, 8, 4)))
    with pytest.raises(GeometryError, match="corner vertices given"):
        relax(dense, square(10.0), RelaxConfig(corner_vertices=(0, 6)))


def test_boundary_out_of_order_is_an_error():
    mesh = centred_grid(2, 2)
    xyz = mesh.vertices.copy()
    xyz[[0, 8]] = xyz[[8, 0]]  # swap two opposite corners
    with pytest.raises(GeometryError, match="not in order"):
        relax(densify(mesh.with_vertices(xyz), 2), ELLIPSE)


def test_ambiguous_corner_is_an_error():
    # a small triangle near the top-right corner: one coarse vertex is the closest to
    # several corners of the square, and three vertices cannot take the four corners
    mesh = shifted_disc(3, 1.0, centre=(8.0, 8.0))
    with pytest.raises(GeometryError, match="3 coarse vertices for the 4 corners"):
        relax(densify(mesh, 2), square(10.0))


def test_orientation_defects_by_hand():
    # two unit squares side by side, then the shared edge dragged past the far side
    xy = np.array([[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]], dtype=float)
    mesh = DenseMesh.from_polygons(np.column_stack([xy, np.zeros(6)]), [[0, 1, 4, 3], [1, 2, 5, 4]])
    assert [a.size for a in orientation_defects(xy, mesh)] == [0, 0]
    folded = xy.copy()
    folded[[1, 4], 0] = 2.5
    inverted, _ = orientation_defects(folded, mesh)
    assert inverted.tolist() == [1]
    dart = xy.copy()
    dart[4] = [0.2, 0.2]  # a reflex corner at vertex 4 of face 0
    inverted, concave = orientation_defects(dart, mesh)
    assert inverted.tolist() == [] and concave.tolist() == [0]
    # vertex 4 dragged onto vertex 1: both faces keep a positive area (face 0 is the triangle
    # 0-1-3, face 1 the triangle 1-2-5) but have collapsed the edge 1-4
    pinched = xy.copy()
    pinched[4] = [1.0, 1e-9]
    inverted, concave = orientation_defects(pinched, mesh)
    assert inverted.tolist() == [0, 1] and concave.tolist() == []
    # a triangle (a, b, c, c): its padding edge is no collapsed edge, nor its corner reflex
    mixed = DenseMesh.from_polygons(np.column_stack([xy, np.zeros(6)]), [[0, 1, 4, 3], [1, 2, 4]])
    assert [a.size for a in orientation_defects(xy, mixed)] == [0, 0]


def test_relax_pinned_vertex_must_be_on_boundary():
    dense = densify(centred_grid(2, 2), 2)
    with pytest.raises(GeometryError, match="pinned vertex"):
        relax(dense, ELLIPSE, pinned=[4])


# ---------------------------------------------------------------- surface
def test_pillow_patch_heights_by_hand():
    patch = pillow_patch(10.0, 2.0)
    corners = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], dtype=float)
    assert np.allclose(patch.height(corners), 0.0)
    assert patch.height(np.array([[5.0, 5.0]]))[0] == pytest.approx(2.0)
    # the free edges are arches 3 h u (1 - u), h = 32/15: 1.6 m at mid-span
    assert patch.height(np.array([[5.0, 0.0], [0.0, 5.0]])) == pytest.approx([1.6, 1.6])
    u = 0.3
    assert patch.height(np.array([[10 * u, 0.0]]))[0] == pytest.approx(3 * 32 / 15 * u * (1 - u))
    # symmetric in x and y
    pts = np.array([[2.0, 3.0], [3.0, 2.0], [8.0, 3.0], [2.0, 7.0]])
    assert np.ptp(patch.height(pts)) == pytest.approx(0.0, abs=1e-12)


def test_bilinear_patch_is_bilinear_interpolation():
    patch = BezierPatch(((0.0, 1.0), (2.0, 5.0)), origin=(1.0, 2.0), size=(2.0, 4.0))
    x, y = 1.5, 5.0
    u, v = 0.25, 0.75
    expected = (1 - u) * (1 - v) * 0 + (1 - u) * v * 1 + u * (1 - v) * 2 + u * v * 5
    assert patch.height(np.array([[x, y]]))[0] == pytest.approx(expected)


def test_patch_rejects_points_outside_and_bad_nets():
    with pytest.raises(GeometryError, match="outside"):
        pillow_patch().height(np.array([[11.0, 5.0]]))
    with pytest.raises(ConfigError, match="control_z"):
        BezierPatch(((1.0,),))
    lifted = pillow_patch().lift(densify(grid(2, 2, (10.0, 10.0)), 2))
    assert lifted.vertices[:, 2].max() == pytest.approx(2.0)


# ---------------------------------------------------------------- unique fixed point
def jittered(dense: DenseMesh, seed: int, size: float) -> DenseMesh:
    """``dense`` with its interior vertices moved at random (a different start)."""
    rng = np.random.default_rng(seed)
    xyz = dense.vertices.copy()
    inner = ~dense.boundary_mask
    xyz[inner, :2] += rng.uniform(-size, size, (int(inner.sum()), 2))
    return dense.with_vertices(xyz)


def test_relaxation_fixed_point_does_not_depend_on_the_start():
    # on the square its corners hold the loop: one fixed point, reached from either start
    dense = densify(grid(3, 2, (10.0, 10.0)), 6)
    start = jittered(dense, 0, 0.3)
    tight = RelaxConfig(tolerance=1e-11)
    a, b = relax(dense, square(10.0), tight), relax(start, square(10.0), tight)
    assert a.converged and b.converged
    assert np.abs(a.mesh.vertices - b.mesh.vertices).max() < 1e-9
    # the default tolerance (1e-9 × the curve length) leaves them within a few 1e-9 of it;
    # the old one (1e-4) left millimetres
    a, b = relax(dense, square(10.0)), relax(start, square(10.0))
    assert np.abs(a.mesh.vertices - b.mesh.vertices).max() < 1e-8 * 40.0
    loose = RelaxConfig(tolerance=1e-4)
    a, b = relax(dense, square(10.0), loose), relax(start, square(10.0), loose)
    assert np.abs(a.mesh.vertices - b.mesh.vertices).max() > 1e-5
    # on the ellipse nothing holds the loop from sliding round: a soft mode, which solving
    # the interior and the boundary in turn resolved slowly (1e-7 of the curve length between
    # the two starts); the joint step leaves about 1e-8 (a tighter tolerance within 1e-9)
    dense = densify(centred_grid(3, 2), 6)
    start = jittered(dense, 0, 0.3)
    a, b = relax(dense, ELLIPSE), relax(start, ELLIPSE)
    assert np.abs(a.mesh.vertices - b.mesh.vertices).max() < 3e-8 * ELLIPSE.length
    tight = RelaxConfig(tolerance=1e-12, iterations=300)
    a, b = relax(dense, ELLIPSE, tight), relax(start, ELLIPSE, tight)
    assert np.abs(a.mesh.vertices - b.mesh.vertices).max() < 1e-9 * ELLIPSE.length


def test_relaxation_budget_spent_is_reported():
    dense = densify(centred_grid(3, 2), 6)
    result = relax(dense, ELLIPSE, RelaxConfig(iterations=3))
    assert not result.converged and result.iterations == 3
    assert result.residual > 1e-9 * ELLIPSE.length


# ---------------------------------------------------------------- on the surface
def test_patch_slopes_match_finite_differences():
    patch = pillow_patch(10.0, 2.0)
    xy = np.random.default_rng(3).uniform(0.5, 9.5, (20, 2))
    h = 1e-6
    dx = (patch.height(xy + [h, 0]) - patch.height(xy - [h, 0])) / (2 * h)
    dy = (patch.height(xy + [0, h]) - patch.height(xy - [0, h])) / (2 * h)
    assert np.allclose(patch.slopes(xy), np.column_stack([dx, dy]), atol=1e-7)
    # the free edge y = 0 is the arch 3 h u (1 - u), h = 32/15: slope 3 h (1 - 2u) / 10
    u = 0.3
    assert patch.slopes(np.array([[10 * u, 0.0]]))[0, 0] == pytest.approx(
        3 * 32 / 15 * (1 - 2 * u) / 10
    )


def surface_fixed_point_gap(mesh: DenseMesh, patch: BezierPatch) -> float:
    """Largest tangential part, over the interior vertices, of the move to the 3D
    area-weighted mean of the face centroids (zero at the fixed point of smoothing on the
    surface with projection back to the closest point), computed face by face."""
    xyz = mesh.vertices
    gaps = []
    for v in np.flatnonzero(~mesh.boundary_mask):
        num, den = np.zeros(3), 0.0
        for f in mesh.polygons():
            if v in f:
                p = xyz[list(f)]
                area = (
                    0.5 * np.linalg.norm(np.cross(p[2] - p[0], p[-1] - p[1]))
                    if len(f) == 4
                    else 0.5 * np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0]))
                )
                num += area * p.mean(axis=0)
                den += area
        move = num / den - xyz[v]
        h = 1e-6
        zx = patch.height(xyz[v : v + 1, :2] + [h, 0]) - patch.height(xyz[v : v + 1, :2] - [h, 0])
        zy = patch.height(xyz[v : v + 1, :2] + [0, h]) - patch.height(xyz[v : v + 1, :2] - [0, h])
        tangents = np.array([[1.0, 0.0, zx[0] / (2 * h)], [0.0, 1.0, zy[0] / (2 * h)]])
        tangents /= np.linalg.norm(tangents, axis=1)[:, None]
        gaps.append(np.abs(tangents @ move).max())
    return max(gaps)


def test_relaxation_on_the_surface_is_at_its_fixed_point():
    patch = pillow_patch(10.0, 2.0)
    dense = densify(grid(3, 3, (10.0, 10.0)), 3)
    on_surface = relax(dense, square(10.0), surface=patch)
    assert on_surface.converged
    xyz = on_surface.mesh.vertices
    assert np.allclose(xyz[:, 2], patch.height(xyz[:, :2]), atol=1e-12)
    assert surface_fixed_point_gap(on_surface.mesh, patch) < 1e-7
    # the plan relaxation lifted is not at that fixed point: the 3D areas matter
    in_plan = patch.lift(relax(dense, square(10.0)).mesh)
    assert surface_fixed_point_gap(in_plan, patch) > 1e-3
    # and the fixed point does not depend on the start
    again = relax(jittered(dense, 1, 0.4), square(10.0), surface=patch)
    assert np.abs(again.mesh.vertices - xyz).max() < 1e-7
