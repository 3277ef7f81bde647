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
from grammar_evo.geometry.planarise import PlanariseConfig, planarise, quad_planes, quad_warps
from grammar_evo.geometry.planes import smallest_eigenvectors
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
    assert face_curvatures(sk, QUAD) == pytest.approx([2 * dl / (np.sqrt(2 + h * h) + np.sqrt(2))])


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
    xyz = np.array(
        [
            [0, 0, 0],
            [1, 0, 0],
            [1, 1, 0],
            [0, 1, 0],
            [3, 0, 0],
            [5, 0, 0],
            [5 + 2 * c, 2 * s, 0],
            [3 + 2 * c, 2 * s, 0],
        ]
    )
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
    p = np.array(values).reshape(1, 4, 3) + np.array([[0, 0, 0], [3, 0, 0], [3, 3, 0], [0, 3, 0]])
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
    # the nearest planar quad is the projection onto its best-fit plane z = t/2: every
    # vertex moves t/2
    assert result.converged and result.planarity < 1e-9
    assert np.allclose(result.mesh.vertices[:, 2], t / 2, atol=1e-9)
    assert np.allclose(result.mesh.vertices[:, :2], tw.vertices[:, :2], atol=1e-9)
    assert result.deviation == pytest.approx(t / 2, rel=1e-8)
    # with the boundary fixed (all four vertices) nothing moves: the warp left is reported
    held = planarise(tw)
    assert held.deviation == 0.0 and not held.converged and held.planarity == pytest.approx(t / 2)


def spherical_dome(nx: int, d: int) -> DenseMesh:
    """A spherical cap (radius 10) over a square grid (a paraboloid would give planar quads)."""
    mesh = densify(grid(nx, nx, (10.0, 10.0)), d)
    xy = mesh.vertices[:, :2] - 5.0
    return mesh.with_vertices(
        np.column_stack([mesh.vertices[:, :2], np.sqrt(100.0 - (xy**2).sum(axis=1))])
    )


def svd_warps(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Largest distance of a quad's vertices to its least-squares plane, by SVD."""
    out = []
    for f in faces:
        p = xyz[f] - xyz[f].mean(axis=0)
        normal = np.linalg.svd(p)[2][-1]
        out.append(np.abs(p @ normal).max())
    return np.array(out)


def test_planarisation_flattens_the_panels_of_a_dome():
    dome = spherical_dome(3, 4)
    before = face_curvatures(dome.vertices, dome.faces)
    assert before.max() > 1e-3
    free = planarise(dome, PlanariseConfig(fix_boundary=False))
    assert free.converged and svd_warps(free.mesh.vertices, dome.faces).max() <= 1e-4
    # with the boundary held the corner panels (three held vertices) fix the planes of the
    # first ring: within its budget the solver gets part of the way, reports the warp left
    # as it is, and leaves the boundary where it was
    result = planarise(dome)
    warp = svd_warps(result.mesh.vertices, dome.faces).max()
    assert result.planarity == pytest.approx(warp, abs=1e-12)
    assert result.converged == (warp <= 1e-4)
    assert warp < 0.2 * svd_warps(dome.vertices, dome.faces).max()
    assert np.array_equal(
        result.mesh.vertices[dome.boundary_mask], dome.vertices[dome.boundary_mask]
    )
    moved = np.linalg.norm(result.mesh.vertices - dome.vertices, axis=1)
    assert result.deviation == pytest.approx(moved.mean())
    # a budget of zero iterations reports the warp and moves nothing
    idle = planarise(dome, PlanariseConfig(iterations=0))
    assert idle.deviation == 0.0 and idle.planarity == pytest.approx(
        svd_warps(dome.vertices, dome.faces).max()
    )


@pytest.mark.slow
def test_planarisation_is_the_nearest_planar_mesh():
    # against SciPy's SLSQP on min Σ m_v |y_v - x_v|² (m_v quads at v) subject to the
    # planarity of every quad (tetrahedron volume 0), the four corners held: the limit of the
    # paper's project-and-merge iteration (see the module docstring)
    from scipy.optimize import minimize

    dome = spherical_dome(2, 2)
    held = np.zeros(dome.n_vertices, dtype=bool)
    held[[0, 2, 6, 8]] = True  # the coarse grid's corners
    free = np.flatnonzero(~held)
    count = np.bincount(dome.faces.reshape(-1), minlength=dome.n_vertices)[free]
    x0 = dome.vertices

    def full(z):
        xyz = x0.copy()
        xyz[free] = z.reshape(-1, 3)
        return xyz

    def volumes(z):
        p = full(z)[dome.faces]
        return np.einsum(
            "ki,ki->k", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])
        )

    def objective(z):
        return float((count[:, None] * (z.reshape(-1, 3) - x0[free]) ** 2).sum())

    best = minimize(
        objective,
        x0[free].reshape(-1),
        method="SLSQP",
        constraints=[{"type": "eq", "fun": volumes}],
        options={"ftol": 1e-13, "maxiter": 500},
    )
    assert best.success
    result = planarise(dome, fixed=held)
    assert result.converged
    assert np.abs(result.mesh.vertices - full(best.x)).max() < 1e-6


def alternating_projections(mesh: DenseMesh, iterations: int) -> np.ndarray:
    """The paper's procedure, plainly: every quad onto its least-squares plane (by SVD), the
    copies of each vertex merged at their mean, the boundary held."""
    xyz = mesh.vertices.copy()
    moving = ~mesh.boundary_mask
    for _ in range(iterations):
        total = np.zeros_like(xyz)
        count = np.zeros(len(xyz))
        for f in mesh.faces:
            p = xyz[f]
            c = p.mean(axis=0)
            normal = np.linalg.svd(p - c)[2][-1]
            np.add.at(total, f, p - np.outer((p - c) @ normal, normal))
            np.add.at(count, f, 1.0)
        xyz[moving] = total[moving] / count[moving, None]
    return xyz


@pytest.mark.slow
def test_gridshell_supermesh_reaches_the_tolerance_that_projections_did_not():
    from grammar_evo.evaluators import GridshellEvaluator
    from problems.gridshell import gridshell_supermesh

    evaluation = GridshellEvaluator().evaluate(gridshell_supermesh()[0])
    assert evaluation.valid, evaluation.reason
    found = evaluation.geometry["form_found"]
    quads = found.faces[~found.is_triangle]
    # 100 rounds of projections (the old budget) leave more than a millimetre of warp
    projected = alternating_projections(found, 100)
    assert svd_warps(projected, quads).max() > 1e-3
    flat = evaluation.geometry["planarised"]
    warp = svd_warps(flat.vertices, quads).max()
    assert warp <= 1e-4 and evaluation.metrics["W"] == pytest.approx(warp, abs=1e-9)
    assert quad_warps(flat.vertices, quads).max() == pytest.approx(warp, abs=1e-12)


def test_newton_curvature_is_the_hessian_of_the_volumes():
    # the curvature blocks against central differences of the volumes' gradient, written out
    # with numpy's cross products
    from grammar_evo.geometry._planar_kernels import curvature_product, pair_vectors
    from grammar_evo.geometry.planar_newton import NewtonCorrection
    from grammar_evo.geometry.planarise import _Constraints

    rng = np.random.default_rng(3)
    mesh = densify(grid(2, 2, (4.0, 4.0)), 3)
    xyz = mesh.vertices + rng.normal(0.0, 0.1, mesh.vertices.shape)
    quads = np.ascontiguousarray(mesh.faces)
    count = np.bincount(quads.reshape(-1), minlength=mesh.n_vertices).astype(float)
    system = _Constraints(quads, ~mesh.boundary_mask, count)
    system.gradients(np.ascontiguousarray(xyz.T))
    mu = rng.normal(size=len(quads))
    d = rng.normal(size=(3, system.moved.size))
    layout = NewtonCorrection(system)._curvature
    product = curvature_product(pair_vectors(mu, system.edges), layout, d.reshape(-1))
    product = product.reshape(3, -1)

    def weighted_gradient(points):
        p = points[quads]
        a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
        ga, gb, gc = np.cross(b, c), np.cross(c, a), np.cross(a, b)
        out = np.zeros_like(points)
        for corner, g in ((0, -(ga + gb + gc)), (1, ga), (2, gb), (3, gc)):
            np.add.at(out, quads[:, corner], mu[:, None] * g)
        return out

    step = np.zeros_like(xyz)
    step[system.moved] = d.T
    h = 1e-6
    fd = (weighted_gradient(xyz + h * step) - weighted_gradient(xyz - h * step)) / (2 * h)
    assert np.abs(fd[system.moved].T - product).max() < 1e-7 * np.abs(product).max()


def test_newton_steps_reach_the_gauss_newton_limit_in_fewer_steps(monkeypatch):
    # with the boundary held, the Newton steps reach planarity (checked by SVD) and the same
    # planar mesh as the Gauss–Newton iteration alone, whose fixed points are the nearest
    # mesh's optimality conditions, run to a tighter tolerance
    import importlib

    planarise_module = importlib.import_module("grammar_evo.geometry.planarise")
    dome = spherical_dome(3, 4)
    result = planarise(dome)
    assert result.converged and svd_warps(result.mesh.vertices, dome.faces).max() <= 1e-9
    monkeypatch.setattr(planarise_module, "_GAUSS_NEWTON_STEPS", 10**6)
    assert planarise(dome).iterations > result.iterations
    plain = planarise(dome, PlanariseConfig(iterations=400, step_tolerance=1e-13))
    assert plain.converged
    assert np.abs(plain.mesh.vertices - result.mesh.vertices).max() < 1e-8


def test_newton_correction_keeps_the_linearised_constraints():
    # the Gauss–Newton step meets the linearised constraints c + J d = 0; the Newton
    # correction added to it must lie in the null space of J (its projections solve with the
    # factorisation's band, in its order and scaling), written out here with numpy's cross
    # products and the same row scaling by the diagonals' cross product
    from grammar_evo.geometry.planarise import _Constraints

    rng = np.random.default_rng(5)
    mesh = densify(grid(2, 2, (4.0, 4.0)), 3)
    quads = np.ascontiguousarray(mesh.faces)
    xyz = mesh.vertices + rng.normal(0.0, 0.05, mesh.vertices.shape)
    start = xyz + rng.normal(0.0, 0.05, xyz.shape)
    start[mesh.boundary_mask] = xyz[mesh.boundary_mask]  # held vertices stay where they are
    count = np.bincount(quads.reshape(-1), minlength=mesh.n_vertices).astype(float)
    system = _Constraints(quads, ~mesh.boundary_mask, count)
    y_t, start_t = np.ascontiguousarray(xyz.T), np.ascontiguousarray(start.T)
    gauss_newton, size = system.step(y_t, start_t)
    newton, _ = system.step(y_t, start_t, trust=1e3)

    p = xyz[quads]
    a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    ga, gb, gc = np.cross(b, c), np.cross(c, a), np.cross(a, b)
    span = np.linalg.norm(np.cross(b, c - a), axis=1)
    grads = np.stack([-(ga + gb + gc), ga, gb, gc], axis=1) / span[:, None, None]

    def linear(d):  # J d, d of shape (n, 3)
        return np.einsum("kjc,kjc->k", grads, d[quads])

    values = np.einsum("kc,kc->k", a, ga) / span
    # (up to the ridge that regularises the multipliers' system)
    assert np.abs(values + linear(gauss_newton.T - xyz)).max() < 1e-9 * np.abs(values).max()
    correction = newton.T - gauss_newton.T
    assert np.abs(correction).max() > 1e-3 * size
    assert np.abs(linear(correction)).max() < 1e-10 * np.abs(correction).max()


def test_kernel_sums_add_as_numpy_reductions():
    # the planarisation's compiled loops reproduce numpy's iterates bit for bit only if their
    # sums add in numpy's pairwise order (blocks of 8 running sums, halves above 128 terms):
    # numpy's own sum of the same terms is the reference, across those boundaries
    from grammar_evo.geometry._planar_kernels import _pairwise_sum

    rng = np.random.default_rng(11)
    for n in (0, 1, 7, 8, 9, 17, 128, 129, 136, 257, 1000, 3001):
        x = rng.normal(size=n + 3) * 10.0 ** rng.uniform(-6, 6, n + 3)
        assert _pairwise_sum(x, 3, n) == x[3:].sum()


def test_plane_of_a_degenerate_quad_is_the_documented_default():
    # four points on one line (or one point) leave the two smallest eigenvalues of the scatter
    # equal (0): no unique plane, and the fit says (0, 0, 1), with nothing off it
    line = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]])
    point = np.full((1, 4, 3), 2.0)
    for quad in (line, point):
        centroid, normal = quad_planes(quad)
        assert normal.tolist() == [[0.0, 0.0, 1.0]]
        assert centroid == pytest.approx(quad.mean(axis=1))
        assert quad_warps(quad[0], np.array([[0, 1, 2, 3]])).tolist() == [0.0]
    # a distinct smallest eigenvalue: diag(3, 1, 2) has eigenvector ±(0, 1, 0)
    x, y, z = smallest_eigenvectors(*map(np.array, ([3.0], [0.0], [0.0], [1.0], [0.0], [2.0])))
    assert (abs(x[0]), abs(y[0]), abs(z[0])) == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)


def test_a_singular_step_raises_the_banded_patterns_error():
    # a vertex at NaN gives its quads' constraints NaN rows, and through the ridge (a mean of
    # the diagonal) every diagonal entry of J W⁻¹ Jᵀ: the compiled assembly gives up and the
    # banded pattern's factorisation raises, naming the first constraint eliminated
    from grammar_evo.geometry.planarise import _Constraints
    from grammar_evo.linalg.cholesky import SingularMatrixError

    mesh = densify(grid(2, 2, (4.0, 4.0)), 3)
    quads = np.ascontiguousarray(mesh.faces)
    count = np.bincount(quads.reshape(-1), minlength=mesh.n_vertices).astype(float)
    system = _Constraints(quads, ~mesh.boundary_mask, count)
    start_t = np.ascontiguousarray(mesh.vertices.T)
    bad = int(np.flatnonzero(~mesh.boundary_mask)[3])
    y_t = start_t.copy()
    y_t[:, bad] = np.nan
    with pytest.raises(SingularMatrixError, match="diagonal entry nan") as error:
        system.step(y_t, start_t)
    assert error.value.index == system.order[0]


def test_curvature_of_parallel_diagonals_and_angles_of_a_triangle():
    # diagonals (0,0,0)-(2,0,0) and (0,1,0)-(2,1,0) are parallel, one apart: dL = 1 and
    # C = 2 dL / (L1 + L2) = 2 / 4
    degenerate = np.array([[0.0, 0, 0], [0.0, 1, 0], [2.0, 0, 0], [2.0, 1, 0]])
    assert face_curvatures(degenerate, QUAD) == pytest.approx([0.5])
    # the right isosceles triangle (a, b, c, c): 90°, 45°, 45° and no fourth corner
    right = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0]])
    angles = corner_angles(right, np.array([[0, 1, 2, 2]]))
    assert angles[0, :3] == pytest.approx([90.0, 45.0, 45.0])
    assert np.isnan(angles[0, 3])
