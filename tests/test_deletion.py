"""Strip deletion on hand-built meshes: results derived by hand."""

import pytest

from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.tracking import add_strips
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from tests.meshes import from_cells, l_shape, plus_shape


def strip_of_faces(mesh, faces):
    (s,) = [i for i, st in enumerate(mesh.strips) if set(st.faces) == set(faces)]
    return s


@pytest.mark.parametrize(("n", "m"), [(2, 2), (3, 2), (4, 3)])
def test_deleting_a_grid_strip_gives_the_smaller_grid(n, m):
    g = grid(n, m)
    for s, strip in enumerate(g.strips):
        d = delete_strips(g, [s])
        assert d.valid and d.keeps_topology and not d.collateral
        # a strip of length m runs across the m rows: it is a column of the n columns
        smaller = grid(n - 1, m) if len(strip.faces) == m else grid(n, m - 1)
        if n == m:
            smaller = grid(n, m - 1)
        assert is_isomorphic(d.mesh, smaller)
        assert d.mesh.n_strips == n + m - 1


def test_input_is_not_modified():
    g = grid(3, 3)
    faces, xyz = g.faces, g.vertices.copy()
    delete_strips(g, [0, 3])
    assert g.faces == faces and (g.vertices == xyz).all()


def test_paper_fig8_collateral_deletion():
    m = l_shape()  # C = face 0, E = face 1, N = face 2
    horizontal = strip_of_faces(m, [0, 1])
    e_vertical = strip_of_faces(m, [1])
    d = delete_strips(m, [horizontal])
    assert d.valid and d.keeps_topology
    assert d.collateral == {e_vertical}
    assert d.n_deleted == 2
    assert d.mesh.n_strips == 2 and d.mesh.n_faces == 1


def test_plus_shape_loses_three_strips_with_its_bar():
    m = plus_shape()  # faces: C, W, E, S, N
    bar = strip_of_faces(m, [0, 1, 2])
    d = delete_strips(m, [bar])
    assert len(d.collateral) == 2
    assert is_isomorphic(d.mesh, grid(1, 2))


def test_merged_vertices_keep_the_boundary_shape():
    g = grid(2, 2, size=(2.0, 2.0))
    bottom_row = strip_of_faces(g, [0, 2])
    d = delete_strips(g, [bottom_row])
    xs, ys = d.mesh.vertices[:, 0], d.mesh.vertices[:, 1]
    # the outline is still the 2 x 2 square: corners stay where they were
    assert ys.min() == 0.0 and ys.max() == 2.0 and xs.min() == 0.0 and xs.max() == 2.0


def test_polyedge_left_by_a_deleted_strip():
    g = grid(2, 1)  # vertex 2i + j
    column0 = strip_of_faces(g, [0])
    d = delete_strips(g, [column0])
    # the column's rungs (0, 2) and (1, 3) collapse to two vertices joined by an edge
    (path,) = d.polyedges.values()
    assert len(path) == 2
    assert (min(path), max(path)) in d.mesh.edges
    assert d.vertex_map[0] == d.vertex_map[2] and d.vertex_map[1] == d.vertex_map[3]


def test_pole_disc_deletion():
    d5 = pole_disc(5)
    radial = next(i for i, s in enumerate(d5.strips) if not s.closed)
    d = delete_strips(d5, [radial])
    assert d.keeps_topology and is_isomorphic(d.mesh, pole_disc(4))
    ring = next(i for i, s in enumerate(d5.strips) if s.closed)
    d = delete_strips(d5, [ring])
    assert not d.valid and "empty" in d.reason


def test_annulus_radial_and_ring_deletions():
    a = annulus(6, 2)
    radial = next(i for i, s in enumerate(a.strips) if not s.closed)
    d = delete_strips(a, [radial])
    assert d.keeps_topology and is_isomorphic(d.mesh, annulus(5, 2))
    ring = next(i for i, s in enumerate(a.strips) if s.closed)
    d = delete_strips(a, [ring])
    assert d.keeps_topology and is_isomorphic(d.mesh, annulus(6, 1))
    one_ring = annulus(6, 1)
    d = delete_strips(one_ring, [next(i for i, s in enumerate(one_ring.strips) if s.closed)])
    assert not d.valid


def test_pieces_touching_at_a_vertex_are_reported_invalid_not_raised():
    # a row of two cells, one cell above the left one, one cell below the right one: deleting
    # the row leaves two cells touching only at the merged middle vertex
    m = from_cells([(0, 0), (1, 0), (0, 1), (1, -1)])
    row = strip_of_faces(m, [0, 1])
    d = delete_strips(m, [row])
    assert not d.valid and d.mesh is None
    assert "non-manifold" in d.reason or "disconnected" in d.reason


def test_unknown_strip_raises():
    with pytest.raises(IndexError, match="strip 9"):
        delete_strips(grid(2, 2), [9])


def test_a_ring_and_a_radial_strip_leave_the_polyedges_that_give_them_back():
    a = annulus(6, 2)  # vertex 6r + i on circle r at angle i; faces 0-5 inner ring, 6-11 outer
    ring, radial = strip_of_faces(a, range(6)), strip_of_faces(a, [0, 6])
    d = delete_strips(a, [ring, radial])
    assert (d.closed, d.ends) == (
        {ring: True, radial: False},
        {ring: (), radial: ("boundary", "boundary")},
    )
    # by hand: the ring merges i with 6 + i, the radial strip 0 with 1, 6 with 7 and 12 with
    # 13; the classes {0, 1, 6, 7}, {2, 8}, {3, 9}, {4, 10}, {5, 11}, {12, 13}, 14 ... 17 are
    # numbered 0 ... 9 in order of their least members, so the ring's rungs (i, 6 + i) leave
    # the closed inner boundary 0-4 and the radial rungs, from the outside in, 5 and 0
    assert d.polyedges == {ring: (0, 1, 2, 3, 4, 0), radial: (5, 0)}
    assert is_isomorphic(d.mesh, annulus(5, 1))
    with pytest.raises(PolyedgeError, match="not undone by one addition"):
        d.restoring_polyedge()
    both = add_strips(d.mesh, [d.polyedges[ring], d.polyedges[radial]])
    assert not both.skipped and is_isomorphic(both.mesh, a)
