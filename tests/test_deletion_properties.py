"""Property tests of strip deletion on random meshes (grids, discs, annuli, deletions)."""

from collections import Counter

import networkx as nx
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from grammar_evo.grammar.deletion import delete_strips, surviving_strips
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic
from tests.strategies import meshes

# too_slow and filter_too_much only mean a loaded machine here, not a wrong answer
SETTINGS = settings(
    max_examples=80,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def independent_topology(mesh):
    """Euler characteristic and boundary count recomputed from the raw face list."""
    edges = Counter()
    for c in mesh.cycles:
        for i in range(len(c)):
            edges[frozenset((c[i], c[(i + 1) % len(c)]))] += 1
    chi = mesh.n_vertices - len(edges) + mesh.n_faces
    boundary = nx.Graph([tuple(e) for e, k in edges.items() if k == 1])
    return chi, nx.number_connected_components(boundary)


@SETTINGS
@given(meshes(), st.data())
def test_valid_single_deletions_keep_topology_and_count_strips(mesh, data):
    s = data.draw(st.integers(0, mesh.n_strips - 1))
    d = delete_strips(mesh, [s])
    if not d.valid:
        assert d.mesh is None and d.reason
        return
    chi0, b0 = independent_topology(mesh)
    chi1, b1 = independent_topology(d.mesh)
    assert d.euler_changed == (chi1 != chi0)
    assert d.boundaries_changed == (b1 != b0)
    if not d.keeps_topology:
        return
    assert d.mesh.n_strips == mesh.n_strips - 1 - len(d.collateral)
    survivors = surviving_strips(mesh, d)
    assert set(survivors) == set(range(mesh.n_strips)) - {s} - d.collateral
    assert sorted(survivors.values()) == list(range(d.mesh.n_strips))


@pytest.mark.slow
@SETTINGS
@given(meshes(), st.data())
def test_deleting_s_then_t_equals_deleting_both(mesh, data):
    assume(mesh.n_strips >= 3)
    picks = data.draw(
        st.lists(st.integers(0, mesh.n_strips - 1), min_size=2, max_size=3, unique=True)
    )
    s_set, t_set = picks[:1], picks[1:]
    first = delete_strips(mesh, s_set)
    assume(first.keeps_topology)
    survivors = surviving_strips(mesh, first)
    assume(all(t in survivors for t in t_set))
    second = delete_strips(first.mesh, [survivors[t] for t in t_set])
    both = delete_strips(mesh, s_set + t_set)
    assume(second.keeps_topology)
    assert both.keeps_topology
    assert is_isomorphic(second.mesh, both.mesh)
    assert canonical_key(second.mesh) == canonical_key(both.mesh)
    assert set(both.collateral) == (
        first.collateral | {t for t in survivors if survivors[t] in second.collateral}
    )


@pytest.mark.slow
@SETTINGS
@given(meshes(), st.data())
def test_multi_deletion_strip_count(mesh, data):
    picks = data.draw(
        st.lists(st.integers(0, mesh.n_strips - 1), min_size=1, max_size=3, unique=True)
    )
    d = delete_strips(mesh, picks)
    if d.keeps_topology:
        assert d.mesh.n_strips == mesh.n_strips - len(picks) - len(d.collateral)
        assert d.mesh.n_faces < mesh.n_faces
