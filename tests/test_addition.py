"""Strip addition on hand-built meshes: every expected number is derived by hand.

Grid vertex ``i * (ny + 1) + j`` sits at column i, row j (``grid(nx, ny)``, unit square), so
in ``grid(3, 3)`` the central face is face 4 with corners 5, 9, 10, 6.
"""

import math
from collections import Counter

import pytest

from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import annulus, grid, pole_disc


def interior_valences(mesh):
    bnd = mesh.boundary_vertices
    return Counter(mesh.valences[v] for v in range(mesh.n_vertices) if v not in bnd)


def row(nx, ny, j):
    """The horizontal polyedge of grid(nx, ny) at row j, from column 0 to column nx."""
    return tuple(i * (ny + 1) + j for i in range(nx + 1))


@pytest.mark.parametrize(("nx", "ny", "j"), [(1, 1, 0), (2, 2, 1), (3, 2, 1), (4, 3, 2), (2, 5, 4)])
def test_a_straight_polyedge_across_a_grid_adds_a_row(nx, ny, j):
    g = grid(nx, ny)
    result = add_strip(g, row(nx, ny, j))
    m = result.mesh
    assert is_isomorphic(m, grid(nx, ny + 1))
    assert (m.n_vertices, m.n_faces, m.n_strips) == (
        (nx + 1) * (ny + 2),
        nx * (ny + 1),
        nx + ny + 1,
    )
    strip = m.strips[result.strip]
    assert not strip.closed and strip.ends == ("boundary", "boundary")
    assert len(strip.faces) == nx and set(strip.faces) == set(result.new_faces)
    on_path = set(row(nx, ny, j))
    for v, copies in result.vertex_map.items():
        assert len(copies) == (2 if v in on_path else 1) and copies[0] == v


def test_a_row_added_to_a_grid_sits_between_its_neighbours():
    g = grid(2, 2)  # spacing 1/2; the new row around y = 1/2
    result = add_strip(g, (1, 4, 7))
    xyz = result.mesh.vertices
    # copies move a third of half an edge (1/12): the ends slide along the boundary
    for v, x in ((1, 0.0), (4, 0.5), (7, 1.0)):
        ys = sorted(xyz[c][1] for c in result.vertex_map[v])
        assert ys == pytest.approx([0.5 - 1 / 12, 0.5 + 1 / 12])
        assert all(xyz[c][0] == pytest.approx(x) for c in result.vertex_map[v])
    untouched = [v for v in range(9) if v not in (1, 4, 7)]
    assert (xyz[untouched] == g.vertices[untouched]).all()


def test_a_closed_strip_around_the_central_face_of_a_3x3_grid():
    g = grid(3, 3)
    result = add_strip(g, (5, 9, 10, 6, 5))
    m = result.mesh
    assert (m.n_faces, m.n_vertices, m.n_strips) == (13, 20, 7)
    assert [s.closed for s in m.strips].count(True) == 1 and m.strips[result.strip].closed
    assert interior_valences(m) == {3: 4, 5: 4}
    # the central face keeps its index; its corners are the four inner copies, of valence 3
    assert all(m.valences[c] == 3 for c in m.faces[4])
    assert m.euler_characteristic == 1 and m.n_boundaries == 1
    # each inner copy moves 1/18 (a sixth of the edge 1/3) along the diagonal to the centre
    corner = m.vertices[[c for c in result.vertex_map[5] if c in m.faces[4]][0]]
    step = 1 / 18 / math.sqrt(2)
    assert corner[:2] == pytest.approx([1 / 3 + step, 1 / 3 + step])


def test_a_polyedge_to_an_interior_vertex_ends_in_a_pole():
    g = grid(2, 2)
    result = add_strip(g, (1, 4))  # from the middle of the left side to the centre
    m = result.mesh
    assert m.poles == {4} and result.vertex_map[4] == (4,)
    assert (m.n_vertices, m.n_faces, len(m.edges), m.n_strips) == (10, 5, 14, 5)
    (pseudo,) = [f for f in m.faces if f[2] == f[3]]
    assert pseudo[2] == 4 and set(pseudo[:2]) == set(result.vertex_map[1])
    assert m.valences[4] == 5
    assert m.strips[result.strip].ends in (("boundary", "pole"), ("pole", "boundary"))
    assert (m.vertices[4] == g.vertices[4]).all()  # a pole end does not move


def test_a_polyedge_between_two_interior_vertices_has_two_pole_ends():
    g = grid(3, 3)  # interior vertices 5, 6, 9, 10
    m = add_strip(g, (5, 9, 10)).mesh
    assert m.poles == {5, 10}
    assert (m.n_vertices, m.n_faces, m.n_strips) == (17, 11, 7)
    assert sum(f[2] == f[3] for f in m.faces) == 2


def test_a_doubled_end_makes_a_pole_on_the_boundary():
    g = grid(2, 2)
    result = add_strip(g, (1, 1, 4, 7))
    m = result.mesh
    assert m.poles == {1} and 1 in m.boundary_vertices and result.vertex_map[1] == (1,)
    assert (m.n_vertices, m.n_faces) == (11, 6)
    assert sorted(m.strips[result.strip].ends) == ["boundary", "pole"]


def test_a_closed_polyedge_along_the_whole_boundary_adds_a_ring():
    g = grid(2, 2)
    result = add_strip(g, (0, 1, 2, 5, 8, 7, 6, 3, 0))
    m = result.mesh
    assert (m.n_vertices, m.n_faces, m.n_strips) == (17, 12, 5)
    assert m.strips[result.strip].closed and len(m.strips[result.strip].faces) == 8
    # inside: the old centre and the inner copies (corners valence 3, sides valence 4)
    assert interior_valences(m) == {3: 4, 4: 5}
    assert len(m.boundaries[0]) == 8 and m.n_boundaries == 1
    # the ring lies outside: the outer copies leave the unit square
    outer = [c for v in (0, 2, 6, 8) for c in result.vertex_map[v] if c in m.boundary_vertices]
    assert all(max(abs(m.vertices[c][0] - 0.5), abs(m.vertices[c][1] - 0.5)) > 0.5 for c in outer)


@pytest.mark.parametrize("loop", [(0, 1, 2, 3, 0), (4, 5, 6, 7, 4)])
def test_a_ring_along_either_boundary_of_an_annulus_gives_the_two_ring_annulus(loop):
    m = add_strip(annulus(4, 1), loop).mesh
    assert is_isomorphic(m, annulus(4, 2))


def test_a_polyedge_along_part_of_the_boundary_adds_a_strip_outside():
    g = grid(2, 1)  # vertices 0..5; bottom side 0, 2, 4
    m = add_strip(g, (0, 2, 4)).mesh
    assert is_isomorphic(m, grid(2, 2))
    assert min(m.vertices[:, 1]) < 0


# the figure-eight through the centre 12 of grid(4, 4): lobes around cells (2, 1) and (1, 2)
CROSSING = (12, 17, 16, 11, 12, 13, 8, 7, 12)
# the same two passes pairing the edges at 12 the other way: lobes around (1, 1) and (2, 2)
TOUCHING = (12, 11, 6, 7, 12, 13, 18, 17, 12)


def test_a_polyedge_passing_a_vertex_twice_crosses_itself_there():
    g = grid(4, 4)
    result = add_strip(g, CROSSING)
    m = result.mesh
    strip = m.strips[result.strip]
    assert strip.closed and strip.is_self_crossing
    assert len(strip.faces) == 10 and len(set(strip.faces)) == 9  # 8 quads + 1 crossed twice
    assert len(result.vertex_map[12]) == 4
    assert (m.n_faces, m.n_vertices, m.n_strips) == (25, 34, 9)
    # the four copies of 12 keep one face each: regular; each lobe: 3 inner, 3 outer copies
    assert all(m.valences[c] == 4 for c in result.vertex_map[12])
    assert interior_valences(m) == {3: 6, 4: 6, 5: 6}  # 4: the copies of 12, and 6 and 18


def test_a_polyedge_touching_itself_at_a_vertex_does_not_cross_there():
    g = grid(4, 4)
    result = add_strip(g, TOUCHING)
    m = result.mesh
    strip = m.strips[result.strip]
    assert strip.closed and not strip.is_self_crossing and len(strip.faces) == 8
    assert (m.n_faces, m.n_vertices, m.n_strips) == (24, 33, 9)
    # 12: the copy inside both lobes keeps two faces and four quads; the two others are
    # outside, with one face and two quads
    assert sorted(m.valences[c] for c in result.vertex_map[12]) == [3, 3, 6]
    assert interior_valences(m) == {3: 8, 4: 2, 5: 6, 6: 1}  # 4: vertices 8 and 16


@pytest.mark.parametrize("polyedge", [CROSSING, TOUCHING, (6, 11, 12, 7, 6), (1, 1, 6, 11)])
def test_deleting_the_new_strip_gives_the_mesh_back(polyedge):
    g = grid(4, 4)
    result = add_strip(g, polyedge)
    back = delete_strips(result.mesh, [result.strip])
    assert back.keeps_topology and not back.collateral
    assert is_isomorphic(back.mesh, g)


def test_old_faces_keep_their_index_and_corner_order():
    g = grid(3, 3)
    result = add_strip(g, (1, 5, 9, 13))
    m = result.mesh
    for f, old in enumerate(g.faces):
        assert tuple(result.origin[c] for c in m.faces[f]) == old
    assert result.new_faces == (9, 10, 11)


def test_an_addition_across_a_pole_disc():
    d = pole_disc(4)  # pole 0, rim 1..4; strips: 4 from the rim to the pole, 1 around it
    m = add_strip(d, (1, 0, 3)).mesh  # straight through the pole
    assert (m.n_vertices, m.n_faces, m.n_strips) == (8, 6, 6)
    # the pole splits into two poles of two pseudo-quads each
    assert len(m.poles) == 2


def test_the_input_is_not_modified():
    g = grid(2, 2)
    faces, xyz = g.faces, g.vertices.copy()
    polyedge = [1, 4, 7]
    add_strip(g, polyedge)
    assert g.faces == faces and (g.vertices == xyz).all() and polyedge == [1, 4, 7]


@pytest.mark.parametrize(
    ("polyedge", "words"),
    [
        ((), "empty"),
        ((3,), "single vertex 3"),
        ((0, 4), "(0, 4) is not along a mesh edge"),  # a diagonal of face 0
        ((0, 1, 0), "uses edge (0, 1) twice"),
        ((0, 1, 4, 3, 0, 1), "uses edge (0, 1) twice"),
        ((0, 1, 1, 2), "vertex 1 is repeated"),
        ((0, 1, 99), "vertex 99 is not in the mesh"),
        ((-1, 0), "vertex -1 is not in the mesh"),
        ((0.5, 1), "sequence of vertex indices"),
        (("0", "1"), "sequence of vertex indices"),
        ((4, 4, 5, 5), "pole ends at both ends"),
    ],
)
def test_invalid_polyedges_raise_a_clear_error(polyedge, words):
    with pytest.raises(PolyedgeError, match=words.replace("(", r"\(").replace(")", r"\)")):
        add_strip(grid(2, 2), polyedge)


def test_one_edge_between_two_interior_vertices_cannot_take_a_strip():
    g = grid(3, 2)  # interior vertices 4 and 7
    with pytest.raises(PolyedgeError, match="single face"):
        add_strip(g, (4, 7))


def test_three_passes_crossing_each_other_at_one_vertex_are_refused():
    d = pole_disc(6)  # the three diameters of the rim hexagon, joined along the rim
    with pytest.raises(PolyedgeError, match="crosses itself more than once at vertex 0"):
        add_strip(d, (1, 0, 4, 5, 0, 2, 3, 0, 6, 1))
