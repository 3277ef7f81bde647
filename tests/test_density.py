"""Density reduction: the paper's "redundant denser versions of the same topology"."""

import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.geometry.densify import densify
from grammar_evo.grammar._density_patch import GLOBAL, NEVER, WorkingMesh, _fan
from grammar_evo.grammar.deletion import delete_strips, surviving_strips
from grammar_evo.grammar.density import (
    _never_density,
    density_strips,
    is_density_deletion,
    reduce_density,
)
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.isomorphism import canonical_labels, is_isomorphic
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from tests import algebra_cases as cases
from tests.meshes import l_shape, plus_shape, relabelled
from tests.strategies import meshes


@pytest.mark.parametrize(("n", "m"), [(1, 1), (2, 2), (4, 3), (5, 1)])
def test_grids_reduce_to_one_quad(n, m):
    assert is_isomorphic(reduce_density(grid(n, m)), grid(1, 1))


def test_reduced_meshes_by_hand():
    # a radial strip of a pole disc changes the pole's valence: no density there; an annulus
    # keeps one ring of three quads; the L and plus shapes are already minimal (corners of
    # valence 2 and concave corners of valence 4 on the boundary)
    assert density_strips(pole_disc(6)) == ()
    assert is_isomorphic(reduce_density(annulus(8, 3)), annulus(3, 1))
    assert density_strips(l_shape()) == ()
    assert density_strips(plus_shape()) == ()


def test_one_by_one_grid_has_no_density_strip():
    assert density_strips(grid(1, 1)) == ()
    assert not is_density_deletion(grid(1, 1), delete_strips(grid(1, 1), [0]))


def random_reduction(mesh, rng):
    while True:
        candidates = density_strips(mesh)
        if not candidates:
            return mesh
        mesh = delete_strips(mesh, [rng.choice(candidates)]).mesh


@settings(max_examples=40, deadline=None)
@given(meshes(max_deletions=2), st.integers(0, 10**6))
def test_result_does_not_depend_on_the_order_of_removal(mesh, seed):
    reference = reduce_density(mesh)
    assert is_isomorphic(random_reduction(mesh, random.Random(seed)), reference)
    assert is_isomorphic(reduce_density(relabelled(mesh, seed)), reference)
    assert density_strips(reference) == ()
    assert len(reference.singularities) == len(mesh.singularities)


def test_dense_compas_mesh_reduces_to_the_coarse_one(examples_dir):
    from tests.meshes import compas_example

    dense = compas_example("dense_quad_mesh_british_museum")
    coarse = compas_example("coarse_quad_mesh_british_museum")
    assert is_isomorphic(reduce_density(dense), coarse)
    assert density_strips(coarse) == ()


@settings(max_examples=60, deadline=None)
@given(meshes(max_deletions=3))
def test_local_precheck_never_rejects_a_density_strip(mesh):
    from grammar_evo.grammar.density import _may_be_density

    for s in range(mesh.n_strips):
        if is_density_deletion(mesh, delete_strips(mesh, [s])):
            assert _may_be_density(mesh, s)


# ---------------------------------------------------------------------- the slow reference
# The rule applied naively, with none of reduce_density's machinery: strips ranked once by
# their least rung under the input's canonical labels, carried through each deletion by
# surviving_strips (ranked afresh by the new mesh's labels should they not map one to one);
# at each step every strip is deleted in full and judged by is_density_deletion, in rank
# order, and the first density-only one goes.


def _ranked(mesh):
    labels = canonical_labels(mesh).tolist()

    def least_rung(s):
        return min(tuple(sorted((labels[a], labels[b]))) for a, b in mesh.strips[s].rungs if a != b)

    return {s: i for i, s in enumerate(sorted(range(mesh.n_strips), key=least_rung))}


def reference_reduction(mesh):
    rank = _ranked(mesh)
    while True:
        for s in sorted(rank, key=rank.get):
            deletion = delete_strips(mesh, [s])
            if is_density_deletion(mesh, deletion):
                break
        else:
            return mesh
        survivors = surviving_strips(mesh, deletion)
        carried = {survivors[t]: r for t, r in rank.items() if t != s and t in survivors}
        mesh = deletion.mesh
        rank = carried if sorted(carried) == list(range(mesh.n_strips)) else _ranked(mesh)


def previous_reduction(mesh):
    """The rule as first written: canonical labels recomputed at every step."""
    while True:
        order = sorted(_ranked(mesh).items(), key=lambda item: item[1])
        for s, _ in order:
            deletion = delete_strips(mesh, [s])
            if is_density_deletion(mesh, deletion):
                mesh = deletion.mesh
                break
        else:
            return mesh


def assert_same_mesh(a, b):
    assert a.faces == b.faces
    np.testing.assert_array_equal(a.vertices, b.vertices)


def dense_version(mesh, density):
    dense = densify(mesh, density)
    polygons = dense.polygons()
    poles = {i: p[2] for i, p in enumerate(polygons) if len(p) == 3}
    return QuadMesh.from_triangles(dense.vertices, polygons, poles)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(meshes(max_deletions=3), st.integers(1, 3), st.integers(0, 10**6))
def test_reduction_is_the_reference_reduction(mesh, density, seed):
    for m in (mesh, dense_version(mesh, density), relabelled(mesh, seed)):
        fast = reduce_density(m)
        assert_same_mesh(fast, reference_reduction(m))
        assert is_isomorphic(fast, previous_reduction(m))


def problem_meshes():
    return sorted(Path(__file__).resolve().parents[1].glob("problems/data/*.json"))


@pytest.mark.slow
@pytest.mark.parametrize("path", problem_meshes(), ids=lambda p: p.stem)
def test_problem_meshes_reduce_as_the_reference(path):
    # not compared with previous_reduction: on the courtyard other orders end elsewhere
    # (test_courtyard_reductions_depend_on_the_order); what the rule promises is the
    # reference's result, up to isomorphism whatever the input's numbering
    mesh = read_compas_json(path)
    for seed, m in enumerate((mesh, dense_version(mesh, 2))):
        fast = reduce_density(m)
        assert_same_mesh(fast, reference_reduction(m))
        assert is_isomorphic(reduce_density(relabelled(m, seed)), fast)


def delete_in_turn(mesh, strips):
    """``mesh`` after deleting ``strips`` (numbers in ``mesh``) one at a time, each a density
    deletion."""
    strips = list(strips)
    while strips:
        deletion = delete_strips(mesh, [strips[0]])
        assert is_density_deletion(mesh, deletion)
        survivors = surviving_strips(mesh, deletion)
        mesh, strips = deletion.mesh, [survivors[t] for t in strips[1:]]
    return mesh


def test_courtyard_reductions_depend_on_the_order():
    # design A's six density-only strips block one another in a cycle 0-2-3-4-9-8-0
    # (2, 3 pass either side of the south pole, 8, 9 of the north one, 0 and 4 run up the
    # west and east sides): after deleting one, each of its two neighbours in the cycle
    # would change a singular vertex. So the rule's end depends on the order: taking 0, 4
    # deletes ten faces (5 + 5), 0, 3, 9 nine (5 + 2 + 2), 2, 9 only four, and no end has a
    # density strip left. The canonical order makes the choice a function of the
    # isomorphism class.
    mesh = read_compas_json(
        Path(__file__).resolve().parents[1] / "problems/data/courtyard_design_a.json"
    )
    assert density_strips(mesh) == (0, 2, 3, 4, 8, 9)
    ends = [delete_in_turn(mesh, order) for order in ([0, 4], [0, 3, 9], [2, 9])]
    assert [mesh.n_faces] + [end.n_faces for end in ends] == [26, 16, 17, 22]
    assert all(density_strips(end) == () for end in ends)
    assert is_isomorphic(reduce_density(mesh), reduce_density(relabelled(mesh, 3)))


def test_grids_reduce_to_the_same_mesh_as_before():
    # on a grid every order leaves the four corners where they were, so the result is
    # exactly the reduction of the rule as first written
    for n, m in [(3, 2), (6, 5), (9, 1)]:
        assert_same_mesh(reduce_density(grid(n, m)), previous_reduction(grid(n, m)))


@pytest.mark.slow
def test_large_grid_is_reduced_in_place(monkeypatch):
    # simple strips are deleted on the working mesh: no full deletion, no canonical
    # labelling after the first
    import grammar_evo.grammar.density as density

    calls = []
    monkeypatch.setattr(density, "delete_strips", lambda *a: calls.append(a))
    labels = density.canonical_labels
    monkeypatch.setattr(density, "canonical_labels", lambda m: calls.append(m) or labels(m))
    reduced = reduce_density(grid(120, 80, size=(12.0, 8.0)))
    assert len(calls) == 1
    assert reduced.faces == ((0, 2, 3, 1),)
    np.testing.assert_array_equal(reduced.vertices[:, :2], [[0, 0], [0, 8], [12, 0], [12, 8]])


def _verdicts(work):
    def kind(v):
        return v if v is None or isinstance(v, (bool, str)) else "density only"

    return {s: kind(work.check(s)) for s in work.strips}


@settings(max_examples=40, deadline=None)
@given(meshes(max_deletions=3), st.integers(1, 2))
def test_only_strips_near_a_deletion_change_status(mesh, density):
    # every strip whose verdict differs after a deletion is among the strips apply returns,
    # the only ones reduce_density checks again
    work = WorkingMesh(dense_version(mesh, density))
    before = _verdicts(work)
    for s, verdict in before.items():
        if verdict == "density only":
            near = work.apply(work.check(s))
            after = _verdicts(work)
            assert {t for t in after if after[t] != before[t]} <= near
            break


def test_fan_of_a_vertex_by_hand():
    # vertex 0 amid quads: four around it (interior, valence 4); three in a row (boundary,
    # valence 4); two that meet only at it (not one fan); a pseudo-quad with its pole there
    around = [(0, 1, 2, 3), (0, 3, 4, 5), (0, 5, 6, 7), (0, 7, 8, 1)]
    assert _fan(0, around) == (4, False)
    assert _fan(0, around[:3]) == (4, True)
    assert _fan(0, [around[0], around[2]]) is None
    assert _fan(0, [(1, 3, 0, 0), (3, 5, 0, 0)]) == (3, True)


@pytest.mark.slow
@settings(max_examples=80, deadline=None)
@given(meshes(max_deletions=3), st.integers(1, 2))
def test_working_mesh_judges_each_strip_as_a_full_deletion(mesh, density):
    # where the working mesh gives a verdict (None defers to the full mesh), it is the one
    # deleting the strip in full gives
    for m in (mesh, dense_version(mesh, density)):
        assert_verdicts_are_full_deletions(m)


def assert_verdicts_are_full_deletions(mesh):
    """Each verdict of the working mesh of ``mesh`` (None defers to the full mesh) is that of
    deleting the strip in full; checking leaves the mesh as it was."""
    work = WorkingMesh(mesh)
    for s in range(mesh.n_strips):
        verdict = work.check(s)
        if verdict is not None:
            full = is_density_deletion(mesh, delete_strips(mesh, [s]))
            assert full == (verdict not in (False, GLOBAL, NEVER)), s
    np.testing.assert_array_equal(work.mesh().vertices, mesh.vertices)


def never_density(mesh):
    """Strips with a rung between two singular vertices or crossing every face of another,
    found from the faces around each edge (not from the strips' own structure)."""
    singular = set(mesh.singularities)
    found = set()
    for s, strip in enumerate(mesh.strips.strips):
        if any(a in singular and b in singular for a, b in strip.rungs if a != b):
            found.add(s)
    for t, strip in enumerate(mesh.strips.strips):
        others = [set(mesh.strips.face_strips[f]) - {t} for f in strip.faces]
        found |= set.intersection(*others)
    return found


@settings(max_examples=40, deadline=None)
@given(meshes(max_deletions=3), st.integers(1, 2), st.integers(0, 10**6))
def test_a_strip_never_density_only_stays_so(mesh, density, seed):
    # through any order of density-only deletions (made in full), a strip merging two
    # singular vertices or taking another along is never density only, and is still one
    mesh = dense_version(mesh, density)
    rng = random.Random(seed)
    never = never_density(mesh)
    assert never == _never_density(mesh)
    while True:
        candidates = density_strips(mesh)
        assert not never & set(candidates)
        if not candidates:
            return
        deletion = delete_strips(mesh, [rng.choice(candidates)])
        survivors = surviving_strips(mesh, deletion)
        assert never <= survivors.keys()
        mesh = deletion.mesh
        assert {survivors[t] for t in never} <= never_density(mesh)
        never = never_density(mesh)


def pole_rings(k, rings):
    """A pole with ``k`` rays and ``rings`` circles around it (``k`` pseudo-quads, then
    rings of quads)."""
    curves = [cases.ray(360 * i / k + 7, (0.0, 0.0)) for i in range(k)]
    curves += [cases.loop((0.0, 0.0), 0.25 + 0.6 * r / max(rings, 1)) for r in range(rings)]
    return cases.arrangement_mesh(curves)


@pytest.mark.parametrize(("k", "rings"), [(4, 2), (5, 3), (6, 3)])
def test_rings_around_a_pole_reduce_as_the_reference(k, rings):
    # every ring of faces but one is density only (the one left keeps the boundary apart
    # from the pole): k pseudo-quads around the pole remain
    mesh = pole_rings(k, rings)
    expected = reference_reduction(mesh)
    assert expected.n_faces == k and len(expected.poles) == 1
    assert_same_mesh(reduce_density(mesh), expected)


def test_an_interior_singularity_that_would_reach_the_boundary_stays():
    # three quads around an interior vertex of valence 3: deleting any strip (two faces)
    # merges that vertex with a boundary one, which becomes a corner of valence 2; the
    # singularity changes, so nothing is density only and the mesh is already reduced
    hexagon = [(np.cos(a), np.sin(a), 0.0) for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
    mesh = QuadMesh([(0.0, 0.0, 0.0), *hexagon], [(0, 1, 2, 3), (0, 3, 4, 5), (0, 5, 6, 1)])
    work = WorkingMesh(mesh)
    assert mesh.n_strips == 3
    assert [work.check(s) for s in range(3)] == [False] * 3
    assert density_strips(mesh) == ()
    assert reduce_density(mesh) is mesh
