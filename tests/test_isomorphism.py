"""Mesh isomorphism and canonical keys, checked against networkx VF2 on random pairs."""

import itertools

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic, isomorphisms, mesh_graph
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.meshes import l_shape, plus_shape, relabelled
from tests.strategies import meshes


def test_mesh_graph_labels():
    g = mesh_graph(pole_disc(4))
    assert g.nodes[0]["pole"] and not g.nodes[1]["pole"]
    assert sum(d["boundary"] for *_, d in g.edges(data=True)) == 4
    assert g.number_of_edges() == 8


def test_boundary_labels_matter():
    # paper Fig. 6: a ring of four quads and the same ring with its hole filled have the same
    # edge graph (the cube graph) but different boundary edges
    ring = annulus(4, 1)
    filled = QuadMesh(ring.vertices, [*ring.faces, (0, 1, 2, 3)])
    ga, gb = mesh_graph(ring), mesh_graph(filled)
    assert nx.is_isomorphic(nx.Graph(ga.edges()), nx.Graph(gb.edges()))
    assert not is_isomorphic(ring, filled)
    assert canonical_key(ring) != canonical_key(filled)


def test_pole_labels_matter():
    # a square split by its diagonal 0-2 into two triangles: both pseudo-quads with their pole
    # at 0, or one with its pole at 1 and the other at 3: same labelled edges, other poles
    xyz = [(0, 0), (1, 0), (1, 1), (0, 1)]
    at_zero = QuadMesh.from_triangles(xyz, [(0, 1, 2), (0, 2, 3)], {0: 0, 1: 0})
    at_sides = QuadMesh.from_triangles(xyz, [(0, 1, 2), (0, 2, 3)], {0: 1, 1: 3})
    assert at_zero.edges == at_sides.edges
    assert at_zero.boundary_edges == at_sides.boundary_edges
    assert not is_isomorphic(at_zero, at_sides)
    assert canonical_key(at_zero) != canonical_key(at_sides)


def test_grid_automorphisms():
    # a 2x2 grid: the 8 symmetries of the square; a 3x2 grid: 4 (its rectangle symmetries)
    assert sum(1 for _ in isomorphisms(grid(2, 2), grid(2, 2))) == 8
    assert sum(1 for _ in isomorphisms(grid(3, 2), grid(3, 2))) == 4
    assert sum(1 for _ in isomorphisms(grid(3, 2), grid(2, 3))) == 4


def test_keys_separate_small_meshes():
    ms = [
        grid(1, 1),
        grid(2, 1),
        grid(2, 2),
        grid(3, 1),
        pole_disc(3),
        pole_disc(4),
        annulus(4, 1),
        annulus(5, 1),
        l_shape(),
        plus_shape(),
    ]
    keys = [canonical_key(m) for m in ms]
    assert len(set(keys)) == len(ms)
    for a, b in itertools.combinations(ms, 2):
        assert not is_isomorphic(a, b)


@settings(max_examples=60, deadline=None)
@given(meshes(), st.integers(0, 2**31))
def test_invariance_under_relabelling_and_face_rotation(mesh, seed):
    other = relabelled(mesh, seed)
    assert is_isomorphic(mesh, other)
    assert canonical_key(mesh) == canonical_key(other)
    bijection = next(isomorphisms(mesh, other))
    assert len(bijection) == mesh.n_vertices


def _deletion_family(mesh):
    out = [mesh]
    for s in range(mesh.n_strips):
        d = delete_strips(mesh, [s])
        if d.valid:
            out.append(d.mesh)
    return out


@pytest.mark.slow
def test_canonical_key_agrees_with_vf2_on_thousands_of_pairs(examples_dir):
    from tests.meshes import compas_example

    family = []
    for base in [
        grid(3, 3),
        grid(4, 2),
        annulus(6, 2),
        pole_disc(5),
        plus_shape(),
        compas_example("coarse_quad_mesh_british_museum_poles"),
        compas_example("coarse_quad_mesh_british_museum"),
    ]:
        for m in _deletion_family(base):
            family.extend(_deletion_family(m)[:6])
    family = family[:120]
    keys = [canonical_key(m) for m in family]
    pairs = 0
    agree_iso = 0
    for i, j in itertools.combinations(range(len(family)), 2):
        a, b = family[i], family[j]
        if (a.n_vertices, len(a.edges)) != (b.n_vertices, len(b.edges)):
            continue
        pairs += 1
        vf2 = nx.is_isomorphic(
            mesh_graph(a),
            mesh_graph(b),
            node_match=lambda x, y: x["pole"] == y["pole"],
            edge_match=lambda x, y: x["boundary"] == y["boundary"],
        )
        assert (keys[i] == keys[j]) == vf2
        agree_iso += vf2
    for k, m in enumerate(family):
        other = relabelled(m, k)
        assert canonical_key(other) == keys[k]
        pairs += 1
    assert pairs >= 1000 and agree_iso >= 50


@pytest.mark.parametrize("mesh", [grid(2, 3), pole_disc(6), annulus(5, 2)])
def test_isomorphisms_preserve_labels(mesh):
    other = relabelled(mesh, 7)
    ga, gb = mesh_graph(mesh), mesh_graph(other)
    for phi in itertools.islice(isomorphisms(mesh, other), 5):
        for u, v, d in ga.edges(data=True):
            assert gb.has_edge(phi[u], phi[v])
            assert gb.edges[phi[u], phi[v]]["boundary"] == d["boundary"]
        for v in ga:
            assert gb.nodes[phi[v]]["pole"] == ga.nodes[v]["pole"]
