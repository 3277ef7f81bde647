"""Densification: counts, topology, poles to fans, and the coarse-to-dense maps."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from grammar_evo.errors import MeshError
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.densify import densify, densify_to, strip_density
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.strategies import meshes


def as_quadmesh(dense: DenseMesh) -> QuadMesh:
    """Validate the dense mesh independently: the core's QuadMesh checks manifoldness,
    orientation and genus, each triangle's repeated corner being its pole."""
    polygons = dense.polygons()
    poles = {i: p[2] for i, p in enumerate(polygons) if len(p) == 3}
    return QuadMesh.from_triangles(dense.vertices, polygons, poles)


@pytest.mark.parametrize(
    ("n_faces", "target", "expected"),
    [
        (16, 500, 6),  # sqrt(31.25) = 5.59
        (4, 500, 11),  # sqrt(125) = 11.18
        (1000, 500, 1),  # below one face per coarse face: never 0
        (4, 25, 3),  # sqrt(6.25) = 2.5 rounds up
        (5, 500, 10),
    ],
)
def test_strip_density_by_hand(n_faces, target, expected):
    mesh = grid(n_faces, 1) if n_faces != 16 else grid(4, 4)
    assert strip_density(mesh, target) == expected


def test_strip_density_rejects_bad_target():
    with pytest.raises(ValueError, match="target_faces"):
        strip_density(grid(1, 1), 0)


def counts(mesh: QuadMesh, d: int) -> tuple[int, int, int]:
    """(vertices, quads, triangles) of the density-d mesh, by hand."""
    n_poles = sum(1 for f in mesh.faces if f[2] == f[3])
    vertices = mesh.n_vertices + len(mesh.edges) * (d - 1) + mesh.n_faces * (d - 1) ** 2
    return vertices, mesh.n_faces * d * d - d * n_poles, d * n_poles


@pytest.mark.parametrize("d", [1, 2, 3, 5])
@pytest.mark.parametrize(
    "mesh", [grid(2, 3), pole_disc(5), annulus(6, 2)], ids=["grid", "pole_disc", "annulus"]
)
def test_counts_topology_and_poles(mesh, d):
    dense = densify(mesh, d)
    v, q, t = counts(mesh, d)
    assert dense.n_vertices == v
    assert dense.n_faces == mesh.n_faces * d * d
    assert int((~dense.is_triangle).sum()) == q
    assert int(dense.is_triangle.sum()) == t
    checked = as_quadmesh(dense)
    assert checked.euler_characteristic == mesh.euler_characteristic == dense.euler_characteristic
    assert checked.n_boundaries == mesh.n_boundaries == len(dense.boundary_loops)


def test_quad_grid_density_three_by_hand():
    # one unit square at density 3: a 4 × 4 lattice of vertices, 9 quads, 12 boundary edges
    dense = densify(grid(1, 1), 3)
    assert dense.n_vertices == 16 and dense.n_faces == 9 and not dense.is_triangle.any()
    assert len(dense.boundary_edges) == 12
    lattice = {(round(x * 3), round(y * 3)) for x, y, _ in dense.vertices}
    assert lattice == {(i, j) for i in range(4) for j in range(4)}


def test_poles_become_fans_of_d_triangles_at_the_pole():
    mesh = pole_disc(5)
    d = 4
    dense = densify(mesh, d)
    tri = dense.faces[dense.is_triangle]
    # every triangle has the pole (coarse vertex 0, dense vertex 0) as its repeated corner
    assert np.all(tri[:, 2] == 0) and np.all(tri[:, 3] == 0)
    assert len(tri) == d * mesh.n_faces
    # the fan closes around the pole: it is an interior vertex of valence d * 5
    fan_edges = {tuple(sorted((int(a), int(b)))) for a, b, *_ in tri}
    assert len(fan_edges) == d * mesh.n_faces
    assert 0 not in dense.boundary_vertices


def test_triangle_in_a_pseudo_quad_density_one():
    dense = densify(pole_disc(3), 1)
    assert dense.polygons() == [(1, 2, 0), (2, 3, 0), (3, 1, 0)]


def test_coarse_vertex_and_edge_maps():
    mesh = pole_disc(6)
    dense = densify(mesh, 3)
    assert np.allclose(dense.vertices[dense.coarse_vertices], mesh.vertices)
    edge_set = {tuple(e) for e in dense.edges.tolist()}
    for (u, v), path in zip(mesh.edges, dense.coarse_edge_paths.tolist(), strict=True):
        assert path[0] == dense.coarse_vertices[u] and path[-1] == dense.coarse_vertices[v]
        for a, b in zip(path, path[1:], strict=False):
            assert (min(a, b), max(a, b)) in edge_set
        # the path runs straight from u to v before relaxation
        t = np.linspace(0, 1, len(path))[:, None]
        assert np.allclose(dense.vertices[path], (1 - t) * mesh.vertices[u] + t * mesh.vertices[v])
    assert np.array_equal(np.bincount(dense.face_origin), np.full(mesh.n_faces, 9))


def test_density_to_target():
    mesh = grid(4, 4)
    dense = densify_to(mesh, 500)
    assert dense.density == 6 and dense.n_faces == 16 * 36


@settings(max_examples=40, deadline=None)
@given(meshes())
def test_properties_on_random_meshes(mesh):
    d = 3
    dense = densify(mesh, d)
    v, q, t = counts(mesh, d)
    assert (dense.n_vertices, int((~dense.is_triangle).sum()), int(dense.is_triangle.sum())) == (
        v,
        q,
        t,
    )
    checked = as_quadmesh(dense)
    assert checked.euler_characteristic == mesh.euler_characteristic
    assert checked.n_boundaries == mesh.n_boundaries
    # coarse boundary vertices stay on the boundary; every triangle sits at a coarse pole
    assert set(dense.coarse_vertices[sorted(mesh.boundary_vertices)].tolist()) <= set(
        dense.boundary_vertices.tolist()
    )
    assert set(dense.faces[dense.is_triangle, 2].tolist()) <= set(
        dense.coarse_vertices[sorted(mesh.poles)].tolist()
    )


def test_dense_mesh_rejects_bad_input():
    with pytest.raises(MeshError, match="out of range"):
        DenseMesh(np.zeros((3, 3)), [[0, 1, 2, 5]])
    with pytest.raises(MeshError, match="neither a quad nor a triangle"):
        DenseMesh(np.zeros((4, 3)), [[0, 1, 1, 1]])
    with pytest.raises(MeshError, match="3 or 4"):
        DenseMesh.from_polygons(np.zeros((5, 3)), [[0, 1, 2, 3, 4]])
    with pytest.raises(ValueError, match="density"):
        densify(grid(1, 1), 0)


def test_with_vertices_keeps_topology_and_checks_shape():
    dense = densify(grid(2, 2), 2)
    edges = dense.edges  # computed before the copy, so carried over
    moved = dense.with_vertices(dense.vertices + 1.0)
    assert moved.edges is edges
    assert np.allclose(moved.vertices, dense.vertices + 1.0)
    with pytest.raises(MeshError, match="shape"):
        dense.with_vertices(np.zeros((2, 3)))
