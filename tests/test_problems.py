"""The paper's two problems: their rules replay to the saved meshes, with the counts by hand."""

from collections import Counter

import pytest

from grammar_evo.design.registry import get_problem
from grammar_evo.mesh.isomorphism import is_isomorphic
from problems.catalog import gridshell_mesh, pillow_mesh, saved_mesh


def test_gridshell_supermesh_rebuilds_to_the_saved_mesh():
    built = gridshell_mesh(rebuild=True)
    assert is_isomorphic(built, gridshell_mesh())
    # one quad (2 strips) plus eight additions
    assert built.n_strips == 10
    assert built.n_boundaries == 1 and built.euler_characteristic == 1


def test_gridshell_groups():
    problem = get_problem("gridshell")
    groups = problem.space.groups
    # two_rings_half_columns: the two initial strips and the two rings are their own mirror
    # images, the columns a pair, the half columns one per quadrant
    assert sorted(len(g) for g in groups) == [1, 1, 1, 1, 2, 4]
    assert problem.objectives == ("LP", "C", "D", "S")


@pytest.mark.slow
def test_pillow_inputs_and_union():
    from problems.pillow import pillow_inputs, pillow_union

    a, b = pillow_inputs()
    # A: 2x2 grid (4) + ring (1) + 4 radial strips ending at one centre pole of valence 8
    assert a.n_strips == 9 and len(a.poles) == 1
    (centre,) = a.poles
    assert a.valence(centre) == 8 and centre not in a.boundary_vertices
    # B: 2x2 grid + ring + 8 strips ending at the four corners, which become poles
    assert b.n_strips == 13 and len(b.poles) == 4
    assert all(p in b.boundary_vertices for p in b.poles)
    result, supermesh = pillow_union()
    # the common submesh is the grid with its ring; the union adds 4 + 8 strips
    assert [s.mesh.n_strips for s in result.submeshes] == [5]
    assert supermesh.n_strips == 17 and len(supermesh.poles) == 5
    assert is_isomorphic(supermesh, pillow_mesh())
    assert is_isomorphic(a, saved_mesh("pillow_design_a"))
    assert is_isomorphic(b, saved_mesh("pillow_design_b"))
    provenance = Counter(result.supermeshes[0].provenance)
    assert provenance == {None: 5, 0: 4, 1: 8}


@pytest.mark.slow
def test_pillow_groups():
    problem = get_problem("pillow")
    # under the two mirrors: the grid's columns and rows (2 + 2), the ring, the radial
    # strips in two pairs, the corner strips in two quadruples
    assert sorted(len(g) for g in problem.space.groups) == [1, 2, 2, 2, 2, 4, 4]


def test_unknown_problem_and_parameters():
    from grammar_evo.errors import ConfigError

    with pytest.raises(ConfigError, match="problem must be one of"):
        get_problem("dome")
    with pytest.raises(ConfigError, match="bad parameters"):
        get_problem("gridshell", colour="red")
