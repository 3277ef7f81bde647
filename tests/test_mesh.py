"""QuadMesh construction, validation and queries, against facts derived by hand."""

import numpy as np
import pytest

from grammar_evo.errors import MeshError
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh, mesh_defect
from tests.meshes import from_cells


def cyclic_equal(a, b):
    a, b = list(a), list(b)
    return len(a) == len(b) and any(a[i:] + a[:i] == b for i in range(len(a)))


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 3), (4, 4), (5, 1)])
def test_grid_counts(n, m):
    g = grid(n, m)
    assert g.n_vertices == (n + 1) * (m + 1)
    assert len(g.edges) == n * (m + 1) + m * (n + 1)
    assert g.n_faces == n * m
    assert g.euler_characteristic == 1
    assert g.n_boundaries == 1 and g.genus == 0
    assert len(g.boundaries[0]) == 2 * (n + m)
    assert len(g.boundary_edges) == 2 * (n + m)
    corners = {0, m, n * (m + 1), n * (m + 1) + m}
    assert set(g.singularities) == corners
    assert not g.poles


def test_ordered_neighbours_and_faces_of_grid():
    g = grid(2, 2)
    # centre vertex 4 at column 1, row 1: right 7, up 5, left 1, down 3, counter-clockwise
    assert cyclic_equal(g.vertex_neighbours(4), [7, 5, 1, 3])
    assert g.valence(4) == 4 and len(g.vertex_faces(4)) == 4
    # bottom middle vertex 3: from the boundary on its right, 6, then up 4, then left 0
    assert g.vertex_neighbours(3) == (6, 4, 0)
    assert g.vertex_faces(3) == (2, 0)
    assert g.valence(0) == 2


def test_boundary_loop_is_ordered_along_face_orientation():
    g = grid(2, 1)
    # vertices: column i, row j -> 2i + j; counter-clockwise around the outside
    assert g.boundaries == ((0, 2, 4, 5, 3, 1),)


def test_annulus_and_pole_disc():
    a = annulus(6, 2)
    assert a.n_boundaries == 2 and a.euler_characteristic == 0 and a.genus == 0
    assert not a.singularities
    d = pole_disc(5)
    assert d.poles == {0}
    assert d.singularities == (0,)
    assert d.n_faces == 5 and d.euler_characteristic == 1
    assert d.valence(0) == 5


def test_pseudo_quad_is_normalised_to_a_b_p_p():
    m = QuadMesh([(0, 0), (1, 0), (0.5, 1)], [(2, 2, 0, 1)])
    assert m.faces == ((0, 1, 2, 2),)
    assert m.poles == {2}
    assert m.cycles == ((0, 1, 2),)


def test_from_triangles_with_face_pole():
    xyz = [(0, 0), (1, 0), (1, 1), (0, 1), (2, 0.5)]
    m = QuadMesh.from_triangles(xyz, [(0, 1, 2, 3), (1, 4, 2)], {1: 4})
    assert m.faces[1] == (2, 1, 4, 4)
    assert m.poles == {4}
    with pytest.raises(MeshError, match="triangle face 1"):
        QuadMesh.from_triangles(xyz, [(0, 1, 2, 3), (1, 4, 2)], {})
    with pytest.raises(MeshError, match="pole 0 is not one of its corners"):
        QuadMesh.from_triangles(xyz, [(0, 1, 2, 3), (1, 4, 2)], {1: 0})


def torus(n=3, m=3):
    def v(i, j):
        return (i % n) * m + (j % m)

    faces = [
        (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)) for i in range(n) for j in range(m)
    ]
    return np.zeros((n * m, 3)), faces


@pytest.mark.parametrize(
    ("vertices", "faces", "message"),
    [
        ([(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 1, 2)], "face 0 .* has 3 vertices"),
        ([(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 0, 1, 1)], "face 0 .* neither a quad"),
        ([(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 1, 2, 9)], "vertex index 9 out of range"),
        ([(0, 0), (1, 0), (1, 1), (0, 1), (5, 5)], [(0, 1, 2, 3)], "vertex 4 belongs to no face"),
        (
            [(0, 0), (1, 0), (1, 1), (0, 1), (2, 0), (2, 1)],
            [(0, 1, 2, 3), (1, 2, 5, 4)],
            "inconsistent orientation: faces 0 and 1 .* edge 1->2",
        ),
        (
            [(0, 0), (1, 0), (1, 1), (0, 1), (2, 0), (2, 1), (1, -1), (0, -1)],
            [(0, 1, 2, 3), (1, 4, 5, 2), (0, 7, 6, 1)][:2] + [(1, 0, 7, 6), (6, 7, 2, 1)],
            r"edge \(1, 2\) is shared by faces",
        ),
        (
            [(0, 0), (1, 0), (1, 1), (0, 1), (3, 0), (4, 0), (4, 1), (3, 1)],
            [(0, 1, 2, 3), (4, 5, 6, 7)],
            "disconnected: 2 pieces",
        ),
        (*torus(), "genus 1"),
        ([(0, 0), (np.nan, 0), (1, 1), (0, 1)], [(0, 1, 2, 3)], "vertex 1 has a non-finite"),
    ],
)
def test_invalid_meshes_name_the_culprit(vertices, faces, message):
    with pytest.raises(MeshError, match=message):
        QuadMesh(vertices, faces)
    assert mesh_defect(vertices, faces) is not None


def test_non_manifold_vertex_is_named():
    # two cells touching only at the point (1, 1), joined by a path of cells around it
    cells = [(0, 0), (-1, 0), (-1, 1), (-1, 2), (0, 2), (1, 2), (1, 1)]
    with pytest.raises(MeshError, match="vertex .* is non-manifold"):
        from_cells(cells)


def test_vertices_are_read_only_and_with_vertices_keeps_topology():
    g = grid(2, 2)
    with pytest.raises(ValueError):
        g.vertices[0, 0] = 5.0
    moved = g.with_vertices(g.vertices + 1.0)
    assert moved.faces == g.faces and moved.n_strips == g.n_strips
    assert np.allclose(moved.vertices, g.vertices + 1.0)
    with pytest.raises(MeshError, match="shape"):
        g.with_vertices(np.zeros((3, 3)))


SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]


@pytest.mark.parametrize("index", [2.7, 2.5, float("nan"), float("inf"), True, "2", None])
def test_a_non_integer_vertex_index_is_refused_not_truncated(index):
    # int(2.7) would silently make the face (0, 1, 2, 3)
    with pytest.raises(MeshError, match=r"face 0 .*: vertex index .* is not an integer"):
        QuadMesh(SQUARE, [(0, 1, index, 3)])


def test_exactly_integral_float_indices_are_taken():
    # a face array read as floats, e.g. by np.loadtxt, holds 2.0 for vertex 2
    m = QuadMesh(SQUARE, np.array([[0, 1, 2, 3]], dtype=float))
    assert m.faces == ((0, 1, 2, 3),) and all(type(v) is int for v in m.faces[0])
    assert QuadMesh(SQUARE, [(np.int32(0), 1, np.float64(2.0), 3)]).faces == ((0, 1, 2, 3),)


def test_from_triangles_refuses_non_integer_corners_and_poles():
    xyz = [*SQUARE, (2, 0.5)]
    with pytest.raises(MeshError, match=r"face 1 .*: vertex index 4\.2 is not an integer"):
        QuadMesh.from_triangles(xyz, [(0, 1, 2, 3), (1, 4.2, 2)], {1: 4})
    with pytest.raises(MeshError, match=r"face 1 .*: pole 4\.5 is not an integer"):
        QuadMesh.from_triangles(xyz, [(0, 1, 2, 3), (1, 4, 2)], {1: 4.5})


@pytest.mark.parametrize("mesh", [grid(3, 2), pole_disc(5), annulus(6, 2), grid(7, 6)])
def test_trusted_mesh_has_the_checked_arrays_and_queries(mesh):
    # a mesh built without the checks (as density reduction builds its results) answers as
    # the checked one: same half-edge arrays, hence the same boundaries, fans and strips
    xyz = np.array(mesh.vertices)
    checked = QuadMesh._from_normalised(xyz.copy(), mesh.faces)
    trusted = QuadMesh._from_normalised(xyz.copy(), mesh.faces, trusted=True)
    for a, b in zip(checked._topology, trusted._topology, strict=True):
        np.testing.assert_array_equal(a, b)
    assert trusted.boundaries == checked.boundaries and trusted.genus == 0
    assert [trusted.vertex_faces(v) for v in range(mesh.n_vertices)] == [
        checked.vertex_faces(v) for v in range(mesh.n_vertices)
    ]
    assert trusted.strips == checked.strips


def test_only_an_untrusted_mesh_is_checked():
    # two quads meeting at a vertex only: the checked constructor names the vertex, the
    # trusted one (for faces known valid) does not look
    xyz = np.zeros((7, 3))
    faces = ((0, 1, 2, 3), (0, 4, 5, 6))
    with pytest.raises(MeshError, match="vertex 0 is non-manifold"):
        QuadMesh._from_normalised(xyz.copy(), faces)
    assert QuadMesh._from_normalised(xyz.copy(), faces, trusted=True).n_faces == 2
