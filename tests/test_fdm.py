"""Force Density Method: hand solutions, equilibrium, load path, singular systems found by
structure."""

from __future__ import annotations

import re

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import event, given, settings
from hypothesis import strategies as st
from scipy.sparse.linalg import spsolve

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.areas import tributary_areas
from grammar_evo.geometry.curves import Ellipse
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.fdm import force_density
from grammar_evo.geometry.relax import relax
from grammar_evo.mesh.primitives import grid, pole_disc


def spider() -> DenseMesh:
    """A free centre (vertex 0) tied by four spokes to the corners of a unit diamond."""
    xyz = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)]
    return DenseMesh.from_polygons(xyz, [(1, 2, 0), (2, 3, 0), (3, 4, 0), (4, 1, 0)])


def test_spider_by_hand():
    mesh = spider()
    loads = np.zeros((5, 3))
    loads[0] = (0.0, 0.0, -1.0)
    result = force_density(mesh, [1, 2, 3, 4], 1.0, loads)
    # 4 q (0 - z) - 1 = 0
    assert np.allclose(result.mesh.vertices[0], [0, 0, -0.25])
    spoke = np.sqrt(1 + 1 / 16)
    # LP = Σ q l²: four spokes and the four diamond sides of length √2
    assert result.load_path == pytest.approx(4 * spoke**2 + 4 * 2.0)
    assert np.allclose(np.sort(result.lengths), [spoke] * 4 + [np.sqrt(2)] * 4)
    # internal forces cancel: the residuals add up to the load, all of it at the supports
    assert np.allclose(result.residuals.sum(axis=0), [0, 0, -1], atol=1e-12)
    assert np.allclose(result.residuals[0], 0.0, atol=1e-15)


def test_symmetric_grid_by_hand():
    # a 2 × 2 grid of unit quads, boundary fixed: the centre hangs on its four edges
    mesh = densify(grid(2, 2, (2.0, 2.0)), 1)
    centre = int(np.flatnonzero(~mesh.boundary_mask)[0])
    loads = np.zeros((mesh.n_vertices, 3))
    loads[centre, 2] = 2.0
    result = force_density(mesh, mesh.boundary_mask, 2.0, loads)
    # 4 q z = p: z = 2 / 8, and it stays over the centre
    assert np.allclose(result.mesh.vertices[centre], [1.0, 1.0, 0.25])
    # LP = q Σ l²: 4 inner edges of length² 1 + 1/16, 8 boundary edges of length 1
    assert result.load_path == pytest.approx(2.0 * (4 * (1 + 1 / 16) + 8))


def test_chain_with_unequal_force_densities():
    # a strip of two quads: the middle rung (vertices 2, 3) is free, the ends fixed;
    # q = 1 on the middle rung's two long edges to the left, 3 to the right
    xyz = [(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0), (2, 0, 0), (2, 1, 0)]
    mesh = DenseMesh.from_polygons(xyz, [(0, 2, 3, 1), (2, 4, 5, 3)])
    q = np.ones(mesh.n_edges)
    right = [(2, 4), (3, 5)]
    for i, e in enumerate(mesh.edges.tolist()):
        if tuple(e) in right:
            q[i] = 3.0
    loads = np.zeros((6, 3))
    loads[[2, 3], 2] = -4.0
    result = force_density(mesh, [0, 1, 4, 5], q, loads)
    # x at vertex 2: 1 (0 - x) + 3 (2 - x) = 0 (the rung is vertical): x = 3/2;
    # y: -y2 - 3 y2 + (y3 - y2) = 0 and (1 - y3) + 3 (1 - y3) + (y2 - y3) = 0: y2 = 1/6,
    # y3 = 5/6; z: -z - 3 z + (z3 - z2) - 4 = 0 with z2 = z3: z = -1
    assert np.allclose(result.mesh.vertices[[2, 3]], [[1.5, 1 / 6, -1], [1.5, 5 / 6, -1]])


def test_equilibrium_on_a_relaxed_gridshell():
    mesh = pole_disc(6, 4.0)
    plan = relax(densify(mesh, 6), Ellipse(7.5, 5.0)).mesh
    loads = np.zeros((plan.n_vertices, 3))
    loads[:, 2] = 0.3 * tributary_areas(plan.vertices, plan.faces, projected=True)
    result = force_density(plan, plan.boundary_mask, 1.0, loads)
    free = ~plan.boundary_mask
    assert np.abs(result.residuals[free]).max() < 1e-10
    assert np.allclose(result.mesh.vertices[~free], plan.vertices[~free])
    assert result.mesh.vertices[free, 2].min() > 0  # an upward load: the shell rises
    # total reaction = total load
    assert np.allclose(result.residuals[~free].sum(axis=0), loads.sum(axis=0))
    # with q = 1 on every edge, each force is its length: the load path is the sum of the
    # squared edge lengths, measured here on the form-found positions
    xyz = result.mesh.vertices
    squared = np.sum((xyz[plan.edges[:, 0]] - xyz[plan.edges[:, 1]]) ** 2, axis=1)
    assert result.load_path == pytest.approx(squared.sum(), rel=1e-12)


@settings(max_examples=20, deadline=None)
@given(st.floats(0.1, 10.0), st.floats(0.1, 10.0))
def test_heights_scale_with_load_over_force_density(q, w):
    # with the boundary at z = 0, z is linear in the load and inverse in q
    mesh = densify(grid(2, 2, (4.0, 4.0)), 3)
    loads = np.zeros((mesh.n_vertices, 3))
    loads[:, 2] = tributary_areas(mesh.vertices, mesh.faces, projected=True)
    base = force_density(mesh, mesh.boundary_mask, 1.0, loads).mesh.vertices[:, 2]
    scaled = force_density(mesh, mesh.boundary_mask, q, w * loads).mesh.vertices[:, 2]
    assert np.allclose(scaled, base * w / q)


def test_bad_input():
    mesh = spider()
    with pytest.raises(ValueError, match="force density"):
        force_density(mesh, [1, 2, 3, 4], 0.0, np.zeros((5, 3)))
    with pytest.raises(ValueError, match="loads"):
        force_density(mesh, [1, 2, 3, 4], 1.0, np.zeros((4, 3)))
    with pytest.raises(GeometryError, match="singular"):
        force_density(mesh, [], 1.0, np.zeros((5, 3)))


def floating_vertex(message: str) -> int:
    """The vertex named by the structural check's error."""
    found = re.search(
        r"free vertex (\d+) is in a connected part of \d+ vert(?:ex|ices) "
        r"joined to no fixed vertex",
        message,
    )
    assert found, message
    return int(found.group(1))


def test_grids_with_nothing_fixed_are_singular():
    # a force density matrix with no fixed vertex is a graph Laplacian: singular, however
    # its last pivot rounds (LAPACK alone accepted 36 of the 60 grids)
    for p in range(1, 6):
        for q in range(1, 5):
            for density in range(1, 9):
                mesh = densify(grid(p, q, (float(p), float(q))), density)
                loads = np.tile([0.0, 0.0, -1.0], (mesh.n_vertices, 1))
                with pytest.raises(GeometryError, match="singular") as caught:
                    force_density(mesh, [], float(density), loads)
                assert 0 <= floating_vertex(str(caught.value)) < mesh.n_vertices


def test_a_floating_grid_beside_a_held_one_is_named():
    # two 2 x 2 grids side by side, not touching; only the left one's boundary is fixed
    left = densify(grid(2, 2, (2.0, 2.0)), 1)
    n = left.n_vertices
    xyz = np.vstack([left.vertices, left.vertices + [5.0, 0.0, 0.0]])
    mesh = DenseMesh(xyz, np.vstack([left.faces, left.faces + n]))
    with pytest.raises(GeometryError) as caught:
        force_density(mesh, np.flatnonzero(left.boundary_mask), 1.0, np.zeros((2 * n, 3)))
    assert n <= floating_vertex(str(caught.value)) < 2 * n


@st.composite
def grid_patches(draw):
    """Up to three grids of quads in one vertex numbering (shuffled), the next grid glued at
    one vertex to the previous one or apart, and a random set of fixed vertices."""
    xyz, faces, offset, starts = [], [], 0, []
    for k in range(draw(st.integers(1, 3))):
        starts.append(offset)
        a, b = draw(st.integers(1, 3)), draw(st.integers(1, 3))
        i, j = np.meshgrid(np.arange(a + 1), np.arange(b + 1), indexing="ij")
        ids = offset + np.arange((a + 1) * (b + 1)).reshape(a + 1, b + 1)
        if k and draw(st.booleans()):
            # glue this grid's first corner onto the last vertex of the previous one
            ids = ids - 1
            ids[0, 0] = offset - 1
        points = np.column_stack([i.ravel() + 10.0 * k, j.ravel(), np.zeros(i.size)])
        xyz.append(points[ids.ravel() >= offset])
        faces.append(
            np.column_stack(
                [
                    ids[:-1, :-1].ravel(),
                    ids[1:, :-1].ravel(),
                    ids[1:, 1:].ravel(),
                    ids[:-1, 1:].ravel(),
                ]
            )
        )
        offset = int(ids.max()) + 1
    xyz, faces = np.vstack(xyz), np.vstack(faces)
    n = len(xyz)
    fixed = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    for start, stop in zip(starts, [*starts[1:], n], strict=True):
        if draw(st.booleans()):
            fixed[start:stop] = False  # this grid's own vertices all free
    relabel = np.array(draw(st.permutations(range(n))), dtype=np.int64)
    moved = np.empty_like(xyz)
    moved[relabel] = xyz
    return DenseMesh(moved, relabel[faces]), fixed[np.argsort(relabel)]


def d_matrix(mesh: DenseMesh, q: np.ndarray) -> sp.csr_matrix:
    """``Cᵀ diag(q) C`` from the edge-vertex incidence ``C``."""
    m = mesh.n_edges
    c = sp.csr_matrix(
        (np.tile([-1.0, 1.0], m), (np.repeat(np.arange(m), 2), mesh.edges.ravel())),
        shape=(m, mesh.n_vertices),
    )
    return (c.T @ sp.diags(q) @ c).tocsr()


@pytest.mark.slow
@settings(max_examples=80, deadline=None)
@given(grid_patches(), st.floats(0.5, 5.0))
def test_free_parts_joined_to_no_fixed_vertex_are_named(case, scale):
    mesh, fixed = case
    n = mesh.n_vertices
    rng = np.random.default_rng(n)
    q = scale * rng.uniform(0.5, 2.0, mesh.n_edges)
    loads = rng.standard_normal((n, 3))
    # the definition, by networkx: components of the free vertices through free-free edges,
    # each needing an edge to a fixed vertex
    free_graph = nx.Graph()
    free_graph.add_nodes_from(np.flatnonzero(~fixed).tolist())
    touching = set()
    for u, v in mesh.edges.tolist():
        if not fixed[u] and not fixed[v]:
            free_graph.add_edge(u, v)
        elif fixed[u] != fixed[v]:
            touching.add(v if fixed[u] else u)
    floating = set()
    for part in nx.connected_components(free_graph):
        if not part & touching:
            floating |= part
    event("a free part floats" if floating else "every free part is held")
    if floating:
        with pytest.raises(GeometryError) as caught:
            force_density(mesh, fixed, q, loads)
        assert floating_vertex(str(caught.value)) in floating
        return
    result = force_density(mesh, fixed, q, loads)
    # D_ff x_f = p_f - D_fx x_x, solved by SuperLU
    d = d_matrix(mesh, q)
    free = np.flatnonzero(~fixed)
    if free.size:
        rhs = loads[free] - d[free][:, fixed] @ mesh.vertices[fixed]
        expected = spsolve(d[free][:, free].tocsc(), rhs).reshape(-1, 3)
        np.testing.assert_allclose(result.mesh.vertices[free], expected, rtol=1e-8, atol=1e-9)
    np.testing.assert_array_equal(result.mesh.vertices[fixed], mesh.vertices[fixed])
