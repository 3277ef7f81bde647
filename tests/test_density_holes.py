"""Density reduction on meshes with inner boundaries: the working mesh against full deletions."""

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import grammar_evo.grammar.density as density
from grammar_evo.errors import MeshError
from grammar_evo.grammar._density_patch import GLOBAL, NEVER, WorkingMesh
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.grammar.density import is_density_deletion, reduce_density
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import annulus, grid
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.test_density import (
    assert_same_mesh,
    assert_verdicts_are_full_deletions,
    dense_version,
    reference_reduction,
)


def grid_with_holes(nx, ny, holes):
    """An ``nx`` × ``ny`` grid without the cells ``holes`` (column, row), unused vertices
    dropped."""
    g = grid(nx, ny)
    gone = {i * ny + j for i, j in holes}  # grid numbers its cells column by column
    kept = [f for k, f in enumerate(g.faces) if k not in gone]
    used = sorted({v for f in kept for v in f})
    index = {v: i for i, v in enumerate(used)}
    return QuadMesh(g.vertices[used], [tuple(index[v] for v in f) for f in kept])


def cell_strips(mesh, nx, ny, cell):
    """The strips of ``mesh`` (an ``nx`` × ``ny`` grid with holes) through grid cell ``cell``."""
    centre = ((cell[0] + 0.5) / nx, (cell[1] + 0.5) / ny)
    for k, f in enumerate(mesh.faces):
        x, y = mesh.vertices[list(f)].mean(axis=0)[:2]
        if abs(x - centre[0]) + abs(y - centre[1]) < 1e-9:
            return set(mesh.strips.face_strips[k])
    raise AssertionError(f"no face at cell {cell}")


def test_frame_around_a_hole_reduces_to_the_coarsest_frame(monkeypatch):
    # a 5 x 5 grid without its middle cell: the two columns (rows) either side of the hole
    # merge into one, each keeping the hole's corners concave (valence 4 on the boundary);
    # the two one-cell strips between the hole and the outer side would close the hole's
    # side, so they stay. What is left is a 3 x 3 grid without its middle cell, all of it
    # reduced in place (no full deletion)
    calls = []
    full = density.delete_strips
    monkeypatch.setattr(density, "delete_strips", lambda *a: calls.append(a) or full(*a))
    reduced = reduce_density(grid_with_holes(5, 5, [(2, 2)]))
    assert calls == []
    assert (reduced.n_faces, reduced.n_boundaries) == (8, 2)
    assert is_isomorphic(reduced, grid_with_holes(3, 3, [(1, 1)]))


def test_a_strip_between_the_hole_and_the_outside_stays():
    # a 4 x 3 grid without cell (1, 1): deleting the column left of the hole would put the
    # hole's side on the outer boundary (one boundary instead of two); the full deletion and
    # the working mesh both reject it. The columns right of the hole merge, leaving the
    # 3 x 3 frame
    mesh = grid_with_holes(4, 3, [(1, 1)])
    (left,) = cell_strips(mesh, 4, 3, (0, 0)) & cell_strips(mesh, 4, 3, (0, 1))
    deletion = delete_strips(mesh, [left])
    assert deletion.boundaries_changed and not is_density_deletion(mesh, deletion)
    assert WorkingMesh(mesh).check(left) in (False, GLOBAL, NEVER)
    assert is_isomorphic(reduce_density(mesh), grid_with_holes(3, 3, [(1, 1)]))


@st.composite
def meshes_with_holes(draw):
    """A grid without some inner cells (an annulus now and then), after a few random
    topology-keeping deletions, densified or not."""
    if draw(st.booleans()):
        mesh = annulus(draw(st.integers(3, 7)), draw(st.integers(1, 3)))
    else:
        nx, ny = draw(st.integers(3, 7)), draw(st.integers(3, 7))
        cells = [(i, j) for i in range(1, nx - 1) for j in range(1, ny - 1)]
        holes = draw(st.sets(st.sampled_from(cells), min_size=1, max_size=3))
        try:
            mesh = grid_with_holes(nx, ny, holes)
        except MeshError:  # two holes meeting at a corner only
            assume(False)
    for _ in range(draw(st.integers(0, 3))):
        if mesh.n_strips < 3:
            break
        deletion = delete_strips(mesh, [draw(st.integers(0, mesh.n_strips - 1))])
        if deletion.keeps_topology:
            mesh = deletion.mesh
    density = draw(st.integers(0, 2))
    return dense_version(mesh, density) if density else mesh


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(meshes_with_holes())
def test_meshes_with_holes_reduce_as_the_reference(mesh):
    assert mesh.n_boundaries >= 2
    assert_verdicts_are_full_deletions(mesh)
    assert_same_mesh(reduce_density(mesh), reference_reduction(mesh))
