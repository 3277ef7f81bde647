"""Property tests of strip addition and polyedge tracking on random meshes.

Meshes: grids, pole discs, annuli, the plus shape and the shared COMPAS examples, optionally
after a few random additions (which bring poles, self-crossing and self-touching strips).
Polyedges: random walks along edges that end on the boundary, close, stop at an interior vertex
or start with a pole mark, passing each vertex at most twice.
"""

from collections import Counter

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar_evo.errors import PolyedgeError
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.deletion import delete_strips, surviving_strips
from grammar_evo.grammar.tracking import add_strips, update_polyedge
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.polyedges import (
    check_path,
    parse_polyedge,
    polyedge_defect,
    polyedge_ends,
)
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from tests.conftest import EXAMPLES
from tests.meshes import compas_example
from tests.strategies import base_meshes
from tests.strategies import meshes as deleted_meshes

SETTINGS = settings(
    max_examples=50,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
COMPAS = (
    [compas_example(p.stem) for p in sorted(EXAMPLES.glob("coarse_*.json"))]
    if (EXAMPLES.is_dir())
    else []
)
KINDS = ("boundary", "closed", "interior", "pole mark", "any")
# reasons add_strips may give for skipping a polyedge that was valid when given
KNOWN_SKIPS = ("single vertex", "rung of the new strip twice", "more than once")


def topology(mesh):
    """Euler characteristic and number of boundaries recomputed from the raw faces."""
    edges = Counter()
    for c in mesh.cycles:
        for i in range(len(c)):
            edges[frozenset((c[i], c[(i + 1) % len(c)]))] += 1
    boundary = nx.Graph([tuple(e) for e, k in edges.items() if k == 1])
    return mesh.n_vertices - len(edges) + mesh.n_faces, nx.number_connected_components(boundary)


def signed_areas(mesh):
    xy = mesh.vertices[:, :2]
    out = []
    for c in mesh.cycles:
        x, y = xy[list(c)].T
        out.append(0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))
    return np.array(out)


@st.composite
def walks(draw, mesh, kind=None):
    """A vertex path along edges of ``mesh`` (no edge twice, no vertex more than twice)."""
    kind = kind or draw(st.sampled_from(KINDS))
    bnd = sorted(mesh.boundary_vertices)
    starts = bnd if kind in ("boundary", "pole mark") else range(mesh.n_vertices)
    path = [draw(st.sampled_from(starts))]
    used = set()
    visits = Counter(path)
    for _ in range(draw(st.integers(1, 14))):
        v = path[-1]
        options = [
            w for w in mesh.vertex_neighbours(v) if frozenset((v, w)) not in used and visits[w] < 2
        ]
        if kind == "closed" and len(path) > 2 and path[0] in options:
            path.append(path[0])
            break
        if not options:
            break
        w = draw(st.sampled_from(options))
        used.add(frozenset((v, w)))
        visits[w] += 1
        path.append(w)
        if kind == "boundary" and w in mesh.boundary_vertices and draw(st.booleans()):
            break
        if kind == "interior" and w not in mesh.boundary_vertices and draw(st.booleans()):
            break
    if kind == "pole mark":
        path.insert(0, path[0])
    return tuple(path)


@st.composite
def meshes(draw, max_additions=2):
    """A base mesh or a COMPAS example, after a few random valid additions."""
    mesh = draw(st.sampled_from(COMPAS)) if COMPAS and draw(st.booleans()) else draw(base_meshes())
    for _ in range(draw(st.integers(0, max_additions))):
        pe = draw(walks(mesh))
        if polyedge_defect(mesh, pe) is None:
            mesh = add_strip(mesh, pe).mesh
    return mesh


def valid_walk(data, mesh, kind=None):
    pe = data.draw(walks(mesh, kind))
    assume(polyedge_defect(mesh, pe) is None)
    return pe


@pytest.mark.slow
@SETTINGS
@given(meshes(), st.data())
def test_an_addition_keeps_the_invariants(mesh, data):
    pe = valid_walk(data, mesh)
    faces, xyz = mesh.faces, mesh.vertices.copy()
    result = add_strip(mesh, pe)
    new = result.mesh
    assert topology(new) == topology(mesh)
    assert new.n_strips == mesh.n_strips + 1
    strip = new.strips[result.strip]
    parts = parse_polyedge(pe)
    assert strip.closed == parts.closed
    assert sorted(strip.ends) == sorted(polyedge_ends(mesh, pe))
    assert set(strip.faces) == set(result.new_faces)
    # every rung of the new strip joins two copies of one old vertex
    assert all(result.origin[a] == result.origin[b] for a, b in strip.rungs)
    for v, copies in result.vertex_map.items():
        assert copies[0] == v and all(result.origin[c] == v for c in copies)
        assert len(copies) == 1 or v in parts.path
    assert sorted(c for cs in result.vertex_map.values() for c in cs) == list(range(new.n_vertices))
    for f, old in enumerate(faces):
        assert tuple(result.origin[c] for c in new.faces[f]) == old
    assert mesh.faces == faces and (mesh.vertices == xyz).all()


@pytest.mark.slow
@SETTINGS
@given(base_meshes(), st.data())
def test_a_single_addition_keeps_planar_faces_counter_clockwise(mesh, data):
    pe = valid_walk(data, mesh)
    assert (signed_areas(add_strip(mesh, pe).mesh) > 0).all()


@pytest.mark.slow
@SETTINGS
@given(meshes(), st.data())
def test_adding_then_deleting_the_new_strip_gives_the_mesh_back(mesh, data):
    result = add_strip(mesh, valid_walk(data, mesh))
    back = delete_strips(result.mesh, [result.strip])
    assert back.keeps_topology and not back.collateral
    assert is_isomorphic(back.mesh, mesh)


def expressible(mesh, s):
    """Whether one addition can give strip ``s`` back after deleting it alone: the deletion is
    clean (valid, no collateral deletion, same topology), no two consecutive rungs share a
    vertex (the strip does not turn around a pole) and no two of its faces share a side edge
    (it does not run along itself)."""
    d = delete_strips(mesh, [s])
    if not d.keeps_topology or d.collateral:
        return False
    strip = mesh.strips[s]
    rungs = [set(r) for r in strip.rungs]
    pairs = list(zip(rungs, rungs[1:], strict=False)) + (
        [(rungs[-1], rungs[0])] if strip.closed else []
    )
    if any(a & b for a, b in pairs):
        return False
    rung_edges = {frozenset(r) for r in strip.rungs}
    sides = Counter()
    for f in set(strip.faces):
        c = mesh.cycles[f]
        for i in range(len(c)):
            e = frozenset((c[i], c[(i + 1) % len(c)]))
            if e not in rung_edges:
                sides[e] += 1
    return all(k == 1 for k in sides.values())


def check_round_trip(mesh, s):
    """Delete strip ``s`` and add it back along its restoring polyedge: the mesh comes back
    exactly when the strip is expressible, and otherwise the polyedge is refused, and rightly
    so: adding along what the strip left does not give the mesh back either."""
    d = delete_strips(mesh, [s])
    if expressible(mesh, s):
        assert is_isomorphic(add_strip(d.mesh, d.restoring_polyedge()).mesh, mesh), s
        return
    with pytest.raises(PolyedgeError):
        d.restoring_polyedge()
    if d.valid and s in d.polyedges:
        try:
            again = add_strip(d.mesh, d.polyedges[s]).mesh
        except PolyedgeError:
            return
        assert not is_isomorphic(again, mesh), s


@pytest.mark.slow
@SETTINGS
@given(st.one_of(meshes(), deleted_meshes()))
def test_deleting_any_strip_then_adding_it_back_gives_the_mesh_or_a_polyedge_error(mesh):
    for s in range(mesh.n_strips):
        check_round_trip(mesh, s)


@pytest.mark.parametrize(
    ("name", "turning"),
    [
        ("coarse_quad_mesh_british_museum", set()),
        ("coarse_quad_mesh_british_museum_poles", {6, 8, 11, 12}),
    ],
)
def test_every_strip_of_the_compas_examples_comes_back_or_is_refused(examples_dir, name, turning):
    mesh = compas_example(name)
    # by hand: every deletion is clean; the corner strips of the pole mesh turn around the
    # boundary poles 0, 3, 16 and 19
    for s in range(mesh.n_strips):
        check_round_trip(mesh, s)
        d = delete_strips(mesh, [s])
        if s in turning:
            with pytest.raises(PolyedgeError, match=f"strip {s} turns around the pole"):
                d.restoring_polyedge()
        else:
            assert add_strip(d.mesh, d.restoring_polyedge()).mesh.n_faces == mesh.n_faces


def test_a_strip_running_along_itself_is_refused():
    disc = add_strip(add_strip(pole_disc(3), (2, 2, 1, 3, 0, 1)).mesh, (0, 1, 6, 5)).mesh
    strip = disc.strips[4]
    # strip 4 crosses faces 10 and 9 in direction 0, so their edges at positions 1 and 3 are
    # its sides: (5, 11), (10, 6) and (6, 10), (9, 1); (6, 10) is a side of both faces
    assert disc.faces[9] == (1, 6, 10, 9) and disc.faces[10] == (6, 5, 11, 10)
    assert strip.directions[strip.faces.index(10)] == strip.directions[strip.faces.index(9)] == 0
    d = delete_strips(disc, [4])
    assert d.keeps_topology and not d.collateral
    with pytest.raises(PolyedgeError, match=r"runs along itself.* 10 and 9 .*\(6, 10\)"):
        d.restoring_polyedge()
    check_round_trip(disc, 4)


@pytest.mark.slow
@SETTINGS
@given(meshes(max_additions=1), st.data())
def test_sequences_of_additions_never_crash_and_keep_the_invariants(mesh, data):
    polyedges = []
    for _ in range(data.draw(st.integers(1, 10))):
        pe = data.draw(walks(mesh))
        if polyedge_defect(mesh, pe) is None:
            polyedges.append(pe)
    assume(polyedges)
    result = add_strips(mesh, polyedges, longest_first=data.draw(st.booleans()))
    new = result.mesh
    assert topology(new) == topology(mesh)
    assert new.n_strips == mesh.n_strips + len(result.steps)
    assert all(any(k in why for k in KNOWN_SKIPS) for why in result.skipped.values())
    added = [s for s in result.strips if s is not None]
    assert len(added) == len(set(added)) == len(result.steps)
    assert {i for i, s in enumerate(result.strips) if s is None} == set(result.skipped)
    copies = sorted(c for cs in result.vertex_map.values() for c in cs)
    assert copies == list(range(new.n_vertices))


@pytest.mark.slow
@SETTINGS
@given(meshes(), st.data())
def test_an_updated_polyedge_follows_the_old_one(mesh, data):
    old = valid_walk(data, mesh)
    added = add_strip(mesh, valid_walk(data, mesh))
    try:
        pe = update_polyedge(old, added)
    except PolyedgeError as err:
        assert "rung of the new strip twice" in str(err)
        return
    check_path(added.mesh, pe)  # along edges, no edge twice
    old_parts, parts = parse_polyedge(old), parse_polyedge(pe)
    read = [added.origin[c] for c in parts.path]
    read = [v for i, v in enumerate(read) if i == 0 or v != read[i - 1]]
    assert tuple(read) == old_parts.path
    assert parts.closed == old_parts.closed and parts.pole_marks == old_parts.pole_marks
    bnd = added.mesh.boundary_vertices
    for end, condition in zip(
        (parts.path[0], parts.path[-1]), polyedge_ends(mesh, old), strict=False
    ):
        assert condition != "boundary" or end in bnd


@pytest.mark.slow
@SETTINGS
@given(meshes(max_additions=1), st.data())
def test_additions_along_disjoint_polyedges_commute(mesh, data):
    first = valid_walk(data, mesh)
    second = valid_walk(data, mesh)
    assume(not set(first) & set(second))
    one = add_strips(mesh, [first, second], longest_first=False)
    other = add_strips(mesh, [second, first], longest_first=False)
    assert not one.skipped and not other.skipped
    assert is_isomorphic(one.mesh, other.mesh)


@st.composite
def grids_and_annuli(draw):
    if draw(st.booleans()):
        return grid(draw(st.integers(2, 4)), draw(st.integers(2, 4)))
    return annulus(draw(st.integers(4, 6)), draw(st.integers(2, 3)))


@pytest.mark.slow
@SETTINGS
@given(grids_and_annuli(), st.data())
def test_strips_deleted_one_by_one_come_back_in_reverse_order(mesh, data):
    """The paper's use: delete strips, carrying the earlier polyedges over each deletion,
    then add them all back; on grids and annuli the result is the input again."""
    current, polyedges = mesh, []
    alive = {s: s for s in range(mesh.n_strips)}
    for s in data.draw(
        st.lists(st.integers(0, mesh.n_strips - 1), min_size=1, max_size=3, unique=True)
    ):
        if s not in alive:
            continue
        d = delete_strips(current, [alive[s]])
        if not d.keeps_topology or d.collateral:
            continue
        polyedges = [update_polyedge(pe, d) for pe in polyedges]
        polyedges.append(d.polyedges[alive[s]])
        survivors = surviving_strips(current, d)
        alive = {a: survivors[b] for a, b in alive.items() if b in survivors}
        current = d.mesh
    assume(polyedges)
    result = add_strips(current, polyedges[::-1], longest_first=False)
    assert not result.skipped
    assert is_isomorphic(result.mesh, mesh)


@SETTINGS
@given(meshes(max_additions=0), st.lists(st.integers(-2, 40), max_size=7))
def test_any_vertex_list_is_added_or_refused_with_a_polyedge_error(mesh, vertices):
    defect = polyedge_defect(mesh, vertices)
    if defect is None:
        assert add_strip(mesh, vertices).mesh.n_strips == mesh.n_strips + 1
    else:
        with pytest.raises(PolyedgeError):
            add_strip(mesh, vertices)
