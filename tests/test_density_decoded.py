"""Density reduction on decoded meshes against the rule's definition.

The decoded meshes of the problems are where :func:`reduce_density` spends its time, and they
take both of its paths: small ones (the pillow and gridshell problems, ``scale`` at g = 16)
are searched for a density-only strip before any labelling, larger ones are labelled first.
On random genomes the result must be the reference reduction of ``tests/test_density.py``
(every strip deleted in full at every step, in rank order), face for face and bit for bit,
and every verdict of the working mesh must be that of the full deletion.
"""

from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import delete_cleared
from grammar_evo.grammar._density_patch import WorkingMesh
from grammar_evo.grammar.density import LOOK_FIRST_FACES, reduce_density
from grammar_evo.mesh.primitives import grid
from tests.test_density import assert_verdicts_are_full_deletions, reference_reduction

PROBLEMS = [("pillow", None), ("gridshell", None), ("scale", 16), ("scale_gridshell", 16)]
LARGER = [("scale", 24), ("scale_gridshell", 24)]


@cache
def space_of(name, g):
    return (get_problem(name) if g is None else get_problem(name, g=g)).space


def decoded(name, g, data):
    """An unreduced decoded mesh of a random genome, or None if the genome is no design."""
    space = space_of(name, g)
    genome = data.draw(st.lists(st.booleans(), min_size=space.n_genes, max_size=space.n_genes))
    return delete_cleared(space, tuple(genome))[0]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "g"), PROBLEMS + LARGER)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_decoded_meshes_reduce_as_the_definition(name, g, data):
    mesh = decoded(name, g, data)
    if mesh is None:
        return
    fast = reduce_density(mesh)
    reference = reference_reduction(mesh)
    assert fast.faces == reference.faces
    assert fast.vertices.tobytes() == reference.vertices.tobytes()
    assert [s.faces for s in fast.strips.strips] == [s.faces for s in reference.strips.strips]


def test_the_problems_take_both_paths():
    # decoded meshes of the pillow problem are searched before labelling, those of
    # scale_gridshell at g = 16 labelled first: the test above checks both paths
    rng = np.random.default_rng(0)
    sizes = {}
    for name, g in [("pillow", None), ("scale_gridshell", 16)]:
        space = space_of(name, g)
        genomes = [tuple(map(bool, rng.integers(0, 2, space.n_genes))) for _ in range(20)]
        meshes = [delete_cleared(space, genome)[0] for genome in genomes]
        sizes[name] = [m.n_faces for m in meshes if m is not None]
    assert min(sizes["pillow"]) <= LOOK_FIRST_FACES
    assert max(sizes["scale_gridshell"]) > LOOK_FIRST_FACES


@pytest.mark.parametrize(("name", "g"), PROBLEMS)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_working_mesh_verdicts_on_decoded_meshes_are_the_full_deletions(name, g, data):
    # where the working mesh judges a strip (None defers to the full mesh), its verdict is
    # that of deleting the strip in full
    mesh = decoded(name, g, data)
    if mesh is None:
        return
    assert_verdicts_are_full_deletions(mesh)


def test_near_reaches_two_rings_of_faces():
    # on a 9 × 9 grid of unit squares the faces around the vertex at (4, 4) are the 2 × 2
    # block of columns and rows 3..4; two rings further out, columns and rows 1..6: six
    # strips each way. The strips through the faces of a vertex at a corner, two rings
    # out: columns and rows 0..2.
    mesh = grid(9, 9, size=(9.0, 9.0))
    work = WorkingMesh(mesh)

    def vertex(x, y):
        return int(np.flatnonzero((mesh.vertices[:, 0] == x) & (mesh.vertices[:, 1] == y))[0])

    def lines(strips):  # each strip by the columns (or rows) its faces lie in
        centres = [mesh.vertices[list(mesh.faces[f])].mean(axis=0) for f in range(mesh.n_faces)]
        out = set()
        for s in strips:
            xy = np.array([centres[f][:2] for f in mesh.strips.strips[s].faces])
            out.add(("x", xy[0, 0]) if np.ptp(xy[:, 0]) == 0 else ("y", xy[0, 1]))
        return out

    expected = {(axis, k + 0.5) for axis in "xy" for k in range(1, 7)}
    assert lines(work.near([vertex(4, 4)])) == expected
    # given wanted strips, the rings may stop early, but only once they hold all of them
    # that two rings hold: columns 1 and 6 are two rings out, column 0 beyond
    column = {lines([s]).pop(): s for s in range(mesh.n_strips)}
    wanted = {column["x", 1.5], column["x", 6.5], column["x", 0.5]}
    found = work.near([vertex(4, 4)], wanted)
    assert wanted & found == wanted - {column["x", 0.5]}
    assert lines(found) <= expected
    assert lines(work.near([vertex(0, 0)])) == {(axis, k + 0.5) for axis in "xy" for k in range(3)}
