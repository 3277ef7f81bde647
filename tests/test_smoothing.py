"""The smoothing energy's areas and gradient, and the Bézier patch's heights, against
independent computations: the energy summed pair by pair and differentiated by finite
differences, the Bernstein sums written out."""

from __future__ import annotations

import importlib
from math import comb

import numpy as np
import pytest

from grammar_evo.geometry.curves import Ellipse, Polygon, square
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.relax import RelaxConfig, relax
from grammar_evo.geometry.smoothing import SmoothingSystem
from grammar_evo.geometry.surface import BezierPatch
from grammar_evo.mesh.primitives import grid

# the module, not the function the package exports under its name
relax_module = importlib.import_module("grammar_evo.geometry.relax")

NET = ((0.0, 0.4, 1.1, 0.3, 0.0), (0.5, 2.0, -0.7, 1.5, 0.2), (0.1, 0.9, 1.3, 0.6, 0.0))
"""Control heights of a patch of degree 2 in x and 4 in y."""
PATCH = BezierPatch(NET, origin=(-1.0, -0.5), size=(4.0, 3.0))


def small_mesh() -> DenseMesh:
    """Two quads and two triangles over [0, 2] x [0, 2], moved off the grid."""
    xy = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1), (0, 2), (1, 2), (2, 2)]
    xy = np.array(xy, dtype=float) + np.random.default_rng(5).uniform(-0.2, 0.2, (9, 2))
    faces = [(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7), (4, 8, 7), (4, 5, 8), (3, 7, 6)]
    return DenseMesh.from_polygons(np.column_stack([xy, np.zeros(9)]), faces)


def polygon_areas(xyz: np.ndarray, mesh: DenseMesh) -> np.ndarray:
    """Areas from the polygons: half the cross product of the diagonals of a quad, of two
    edges of a triangle."""
    out = []
    for f in mesh.polygons():
        p = xyz[list(f)]
        if len(f) == 4:
            out.append(0.5 * np.linalg.norm(np.cross(p[2] - p[0], p[3] - p[1])))
        else:
            out.append(0.5 * np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])))
    return np.array(out)


def pair_energy(xyz: np.ndarray, mesh: DenseMesh, areas: np.ndarray) -> float:
    """``Σ_f (A_f / k_f) Σ_{v<w in f} |x_v - x_w|² / 2`` with the areas given."""
    total = 0.0
    for f, area in zip(mesh.polygons(), areas, strict=True):
        f = list(f)
        for i in range(len(f)):
            for j in range(i + 1, len(f)):
                total += area / len(f) * np.sum((xyz[f[i]] - xyz[f[j]]) ** 2) / 2
    return total


def lifted(xy: np.ndarray) -> np.ndarray:
    return np.column_stack([xy, PATCH.height(xy)])


@pytest.mark.parametrize("on_surface", [False, True])
def test_areas_and_gradient_are_those_of_the_pair_energy(on_surface):
    mesh = small_mesh()
    system = SmoothingSystem(mesh, np.zeros(0, dtype=np.int64))
    xy = mesh.vertices[:, :2].copy()
    lift = lifted if on_surface else (lambda p: np.column_stack([p, np.zeros(len(p))]))
    points = lift(xy) if on_surface else xy
    slopes = PATCH.slopes(xy) if on_surface else None
    areas, gradient = system.areas_and_gradient(points, slopes)
    frozen = polygon_areas(lift(xy), mesh)
    np.testing.assert_allclose(areas, frozen, rtol=1e-12)
    # central differences of the energy in each plan coordinate, the areas frozen, the
    # heights following the surface
    h = 1e-6
    expected = np.zeros_like(xy)
    for v in range(len(xy)):
        for k in range(2):
            up, down = xy.copy(), xy.copy()
            up[v, k] += h
            down[v, k] -= h
            diff = pair_energy(lift(up), mesh, frozen) - pair_energy(lift(down), mesh, frozen)
            expected[v, k] = diff / (2 * h)
    np.testing.assert_allclose(gradient, expected, atol=1e-7)
    pair_weights = (frozen / mesh.corner_count)[system.pair_face]
    np.testing.assert_allclose(system.weights(points), pair_weights, rtol=1e-12)


def bernstein_height(u: float, v: float) -> float:
    net = np.array(NET)
    m, n = net.shape[0] - 1, net.shape[1] - 1
    return sum(
        comb(m, i) * u**i * (1 - u) ** (m - i) * comb(n, j) * v**j * (1 - v) ** (n - j) * net[i, j]
        for i in range(m + 1)
        for j in range(n + 1)
    )


def test_patch_heights_and_slopes_are_the_bernstein_sums():
    xy = np.random.default_rng(2).uniform([-1.0, -0.5], [3.0, 2.5], (25, 2))
    u, v = (xy[:, 0] + 1.0) / 4.0, (xy[:, 1] + 0.5) / 3.0
    expected = [bernstein_height(a, b) for a, b in zip(u, v, strict=True)]
    height, slopes = PATCH.height_and_slopes(xy)
    np.testing.assert_allclose(height, expected, atol=1e-13)
    np.testing.assert_allclose(PATCH.height(xy), expected, atol=1e-13)
    h = 1e-6
    dx = [
        (bernstein_height(a + h / 4, b) - bernstein_height(a - h / 4, b)) / (2 * h)
        for a, b in zip(u, v, strict=True)
    ]
    dy = [
        (bernstein_height(a, b + h / 3) - bernstein_height(a, b - h / 3)) / (2 * h)
        for a, b in zip(u, v, strict=True)
    ]
    np.testing.assert_allclose(slopes, np.column_stack([dx, dy]), atol=1e-8)


def test_polygon_tangents_are_the_unit_sides_outgoing_at_corners():
    # a trapezoid with sides 4 (along x), 3√2 (up and back at 45°), 1 (back along x), 3 (down)
    trapezoid = Polygon(((0.0, 0.0), (4.0, 0.0), (1.0, 3.0), (0.0, 3.0)))
    slant = np.array([-1.0, 1.0]) / np.sqrt(2.0)
    top = 4.0 + 3.0 * np.sqrt(2.0)  # where the side along -x starts
    assert trapezoid.length == pytest.approx(top + 4.0)
    s = np.array([0.0, 2.0, 4.0, 5.0, top, top + 1.5, -0.5, 2.0 + trapezoid.length])
    expected = [[1, 0], [1, 0], slant, slant, [-1, 0], [0, -1], [0, -1], [1, 0]]
    np.testing.assert_allclose(trapezoid.tangent(s), expected, atol=1e-15)


def test_ellipse_tangents_are_the_unit_derivatives():
    ellipse = Ellipse(3.0, 2.0, centre=(1.0, -1.0))
    angle = np.linspace(0.0, 2 * np.pi, 9)
    # at angle t the point is centre + (a cos t, b sin t), the derivative (-a sin t, b cos t)
    s = ellipse.project(np.column_stack([1.0 + 3.0 * np.cos(angle), -1.0 + 2.0 * np.sin(angle)]))
    d = np.column_stack([-3.0 * np.sin(angle), 2.0 * np.cos(angle)])
    expected = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    np.testing.assert_allclose(ellipse.tangent(s), expected, atol=1e-9)


def test_settled_areas_skip_the_scheduled_refactorisations(monkeypatch):
    # counted through the interior factorisations: with the areas settled (changed by at
    # most _REFRESH_CHANGE) a scheduled refresh is skipped, and the fixed point stays
    dense = densify(shifted_grid(), 4)
    made = []
    factorise = SmoothingSystem.interior_factor

    def counted(self, weights):
        made.append(1)
        return factorise(self, weights)

    monkeypatch.setattr(SmoothingSystem, "interior_factor", counted)
    config = RelaxConfig(tolerance=1e-10)
    skipping = relax(dense, square(10.0), config)
    n_skipping = len(made)
    made.clear()
    monkeypatch.setattr(relax_module, "_REFRESH_CHANGE", -1.0)  # refresh at every scheduled one
    full = relax(dense, square(10.0), config)
    assert skipping.converged and full.converged
    assert len(made) == sum(i <= full.iterations for i in relax_module._REFRESH)
    assert 1 <= n_skipping < len(made)
    assert np.abs(skipping.mesh.vertices - full.mesh.vertices).max() < 1e-8


def shifted_grid():
    """A 3 x 3 grid over [0, 10]² with its inner vertices drawn off their places."""
    mesh = grid(3, 3, (10.0, 10.0))
    xyz = mesh.vertices.copy()
    inner = [v for v in range(len(xyz)) if v not in mesh.boundary_vertices]
    xyz[inner, :2] += np.random.default_rng(4).uniform(-0.8, 0.8, (len(inner), 2))
    return mesh.with_vertices(xyz)
