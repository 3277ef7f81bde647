"""Polyedge helpers, polyedge tracking over both rules, and sequences of additions.

Grid vertex ``i * (ny + 1) + j`` sits at column i, row j (``grid(nx, ny)``); every expected
value below is derived by hand.
"""

import pytest

from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.tracking import add_strips, update_polyedge
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.polyedges import (
    canonical_polyedge,
    check_path,
    is_closed,
    parse_polyedge,
    polyedge_defect,
    polyedge_edges,
    polyedge_ends,
)
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from tests.meshes import compas_example, l_shape


def strip_of_faces(mesh, faces):
    (s,) = [i for i, st in enumerate(mesh.strips) if set(st.faces) == set(faces)]
    return s


def projection(polyedge, addition):
    """The updated polyedge read back in old vertices, repeats collapsed."""
    out = []
    for c in parse_polyedge(polyedge).path:
        v = addition.origin[c]
        if not out or out[-1] != v:
            out.append(v)
    return tuple(out)


# ---------------------------------------------------------------- representation
@pytest.mark.parametrize(
    ("polyedge", "path", "closed", "marks"),
    [
        ((1, 2, 3, 1), (1, 2, 3, 1), True, (False, False)),
        ((1, 2, 3), (1, 2, 3), False, (False, False)),
        ((1, 1, 2, 3), (1, 2, 3), False, (True, False)),
        ((1, 2, 3, 3), (1, 2, 3), False, (False, True)),
        ((1, 1, 2, 1, 1), (1, 2, 1), False, (True, True)),
        ((4,), (4,), False, (False, False)),
        ((4, 4), (4,), False, (False, False)),
    ],
)
def test_parse_polyedge(polyedge, path, closed, marks):
    parts = parse_polyedge(polyedge)
    assert (parts.path, parts.closed, parts.pole_marks) == (path, closed, marks)
    assert is_closed(polyedge) == closed
    if len(set(polyedge)) > 1:
        assert parts.encode() == tuple(polyedge)


def test_polyedge_edges_are_sorted_pairs_in_order():
    assert polyedge_edges((3, 2, 5, 5)) == ((2, 3), (2, 5))


@pytest.mark.parametrize(
    ("polyedge", "canonical"),
    [
        ((3, 2, 1), (1, 2, 3)),
        ((1, 2, 3), (1, 2, 3)),
        ((2, 2, 1, 0), (0, 1, 2, 2)),
        ((5, 9, 10, 6, 5), (5, 6, 10, 9, 5)),
        ((10, 6, 5, 9, 10), (5, 6, 10, 9, 5)),
        ((9, 5, 6, 10, 9), (5, 6, 10, 9, 5)),
        ((7,), (7,)),
    ],
)
def test_canonical_polyedge(polyedge, canonical):
    assert canonical_polyedge(polyedge) == canonical


def test_end_conditions():
    g = grid(2, 2)  # centre 4, boundary elsewhere
    assert polyedge_ends(g, (1, 4)) == ("boundary", "pole")
    assert polyedge_ends(g, (1, 1, 4, 7)) == ("pole", "boundary")
    assert polyedge_ends(g, (0, 1, 4, 3, 0)) == ()
    assert polyedge_ends(g, (4,)) == ()


def test_polyedge_defect_says_why():
    g = grid(2, 2)
    assert polyedge_defect(g, (1, 4, 7)) is None
    assert "not along a mesh edge" in polyedge_defect(g, (0, 4))
    assert "single vertex" in polyedge_defect(g, (4,))


def test_check_path_accepts_single_vertices_and_optionally_repeated_edges():
    g = grid(2, 2)
    assert check_path(g, (4,)).path == (4,)
    assert check_path(g, (0, 1, 0), repeated_edges=True).path == (0, 1, 0)
    with pytest.raises(PolyedgeError, match="twice"):
        check_path(g, (0, 1, 0))


# ---------------------------------------------------------------- what a deletion leaves
def test_a_grid_column_leaves_an_edge_that_gives_it_back():
    g = grid(2, 1)
    d = delete_strips(g, [strip_of_faces(g, [0])])
    (pe,) = d.polyedges.values()
    assert len(pe) == 2 and not is_closed(pe)
    assert is_isomorphic(add_strip(d.mesh, pe).mesh, g)


def test_a_closed_strip_leaves_a_closed_polyedge():
    a = annulus(4, 2)
    inner_ring = strip_of_faces(a, [0, 1, 2, 3])
    d = delete_strips(a, [inner_ring])
    pe = d.polyedges[inner_ring]
    assert is_closed(pe) and len(pe) == 5
    assert is_isomorphic(add_strip(d.mesh, pe).mesh, a)


def test_a_strip_ending_at_a_pole_leaves_a_doubled_end():
    disc = pole_disc(5)
    radial = strip_of_faces(disc, [0])
    d = delete_strips(disc, [radial])
    pe = d.polyedges[radial]
    assert len(pe) == 3 and pe[1] == pe[2] == d.vertex_map[0]
    assert is_isomorphic(add_strip(d.mesh, pe).mesh, disc)


def test_a_strip_whose_rungs_all_merge_leaves_a_single_vertex():
    m = l_shape()  # C = face 0, E = face 1, N = face 2
    vertical = strip_of_faces(m, [0, 2])
    n_across = strip_of_faces(m, [2])  # both its rungs are rungs of the vertical strip
    d = delete_strips(m, [vertical, n_across])
    assert d.keeps_topology and d.mesh.n_faces == 1
    pe = d.polyedges
    assert len(pe[n_across]) == 1 and len(pe[vertical]) == 2


def test_polyedges_need_a_valid_deletion():
    g = grid(1, 1)
    d = delete_strips(g, [0])
    assert d.mesh is None
    with pytest.raises(PolyedgeError, match="no result mesh"):
        _ = d.polyedges


def test_compas_pole_strips_come_back_and_corner_strips_shrink(examples_dir):
    mesh = compas_example("coarse_quad_mesh_british_museum_poles")
    # strip 5 runs between the boundary poles 0 and 3; strip 6 turns around pole 3
    assert mesh.strips[5].rungs[0] == (0, 0) and mesh.strips[5].rungs[-1] == (3, 3)
    d = delete_strips(mesh, [5])
    pe = d.polyedges[5]
    assert pe[0] == pe[1] and pe[-1] == pe[-2]  # pole ends on the boundary
    assert is_isomorphic(add_strip(d.mesh, pe).mesh, mesh)
    turning = delete_strips(mesh, [6])
    assert len(turning.polyedges[6]) == 1


# ---------------------------------------------------------------- updates after a deletion
def test_a_row_loses_the_edge_a_deleted_column_had():
    g = grid(3, 3)
    middle_column = strip_of_faces(g, [3, 4, 5])
    d = delete_strips(g, [middle_column])
    pe = update_polyedge((1, 5, 9, 13), d)
    assert pe == (d.vertex_map[1], d.vertex_map[5], d.vertex_map[13])
    assert d.vertex_map[5] == d.vertex_map[9]


def test_a_polyedge_along_a_rung_shrinks_to_a_vertex():
    g = grid(2, 2)
    d = delete_strips(g, [strip_of_faces(g, [0, 2])])  # the bottom row: rungs (0, 1), (3, 4)..
    assert update_polyedge((3, 4), d) == (d.vertex_map[3],)


def test_update_needs_a_valid_result():
    g = grid(1, 1)
    with pytest.raises(PolyedgeError, match="no result mesh"):
        update_polyedge((0, 1), delete_strips(g, [0]))
    with pytest.raises(TypeError):
        update_polyedge((0, 1), g)


# ---------------------------------------------------------------- updates after an addition
def test_a_polyedge_crossing_the_new_strip_takes_its_rung():
    g = grid(2, 2)
    added = add_strip(g, (3, 4, 5))  # the vertical middle line
    pe = update_polyedge((1, 4, 7), added)  # the horizontal one
    assert len(pe) == 4 and pe[0] == 1 and pe[-1] == 7
    assert set(pe[1:3]) == set(added.vertex_map[4])
    assert polyedge_defect(added.mesh, pe) is None


def test_a_closed_loop_crossing_the_new_strip_twice():
    g = grid(4, 4)
    loop = (6, 11, 16, 17, 18, 13, 8, 7, 6)  # around the central 2 x 2 block
    added = add_strip(g, (10, 11, 12, 13, 14))  # the vertical line i = 2
    pe = update_polyedge(loop, added)
    assert is_closed(pe) and len(pe) == 11  # 8 edges and 2 rungs
    assert projection(pe, added) == loop
    assert polyedge_defect(added.mesh, pe) is None


def test_a_polyedge_along_the_added_one_follows_one_side():
    g = grid(2, 2)
    added = add_strip(g, (1, 4, 7))
    pe = update_polyedge((1, 4, 7), added)
    assert len(pe) == 3 and projection(pe, added) == (1, 4, 7)
    assert polyedge_defect(added.mesh, pe) is None


def test_a_boundary_end_stays_on_the_boundary():
    g = grid(2, 2)
    added = add_strip(g, (4, 3, 6, 7))  # from the centre down to 3, then along the boundary
    pe = update_polyedge((3, 4, 5), added)
    assert len(pe) == 3 and pe[0] in added.mesh.boundary_vertices
    assert projection(pe, added) == (3, 4, 5)


def test_an_end_that_ran_along_the_boundary_into_a_corner_still_does():
    square = grid(1, 1)  # 0 (0, 0), 1 (0, 1), 2 (1, 0), 3 (1, 1)
    added = add_strip(square, (0, 2))  # a strip below the bottom side
    pe = update_polyedge((1, 0), added)  # the left side, ending at the corner 0
    assert len(pe) == 3 and added.mesh.valences[pe[-1]] == 2
    assert is_isomorphic(add_strip(added.mesh, pe).mesh, grid(2, 2))


def test_pole_marks_and_single_vertices_carry_over():
    g = grid(2, 2)
    added = add_strip(g, (3, 4, 5))
    pe = update_polyedge((1, 1, 4, 7), added)
    assert pe[0] == pe[1] == 1 and len(pe) == 5
    assert update_polyedge((0,), added) == (0,)
    # a vertex split in two becomes the rung between its copies
    assert set(update_polyedge((3,), added)) == set(added.vertex_map[3])


def test_a_polyedge_not_of_the_source_mesh_is_refused():
    added = add_strip(grid(2, 2), (3, 4, 5))
    with pytest.raises(PolyedgeError, match="not an edge"):
        update_polyedge((0, 4), added)


# ---------------------------------------------------------------- sequences
def test_two_crossing_lines_make_a_3x3_grid():
    g = grid(2, 2)
    result = add_strips(g, [(1, 4, 7), (3, 4, 5)])
    assert is_isomorphic(result.mesh, grid(3, 3)) and not result.skipped
    assert sorted(result.strips) == [4, 5]
    assert len(result.vertex_map[4]) == 4
    assert [len(result.vertex_map[v]) for v in (1, 3, 5, 7)] == [2, 2, 2, 2]
    assert [len(result.vertex_map[v]) for v in (0, 2, 6, 8)] == [1, 1, 1, 1]


def test_longest_polyedges_go_first():
    g = grid(2, 2)
    assert add_strips(g, [(1, 4), (3, 4, 5)]).order == (1, 0)
    assert add_strips(g, [(1, 4), (3, 4, 5)], longest_first=False).order == (0, 1)


def test_a_single_vertex_is_skipped_with_a_reason():
    g = grid(2, 2)
    result = add_strips(g, [(0,), (1, 4, 7)])
    assert result.strips[0] is None and "single vertex 0" in result.skipped[0]
    assert is_isomorphic(result.mesh, grid(2, 3))


def test_a_single_vertex_split_in_two_interior_copies_gives_no_strip():
    g = grid(2, 2)
    result = add_strips(g, [(4,), (1, 4, 7)])  # the centre splits: its rung is interior
    assert result.strips[0] is None and "pole ends at both ends" in result.skipped[0]


def test_a_single_vertex_split_by_an_earlier_addition_is_added_along_the_rung():
    square = grid(1, 1)
    result = add_strips(square, [(0,), (0, 2)])  # the edge goes first
    assert not result.skipped and result.order == (1, 0)
    assert is_isomorphic(result.mesh, l_shape())


def test_add_strips_refuses_a_polyedge_off_the_edges():
    with pytest.raises(PolyedgeError, match="polyedge 1"):
        add_strips(grid(2, 2), [(1, 4, 7), (0, 4)])
