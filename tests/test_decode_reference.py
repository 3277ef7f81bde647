"""Decoding's fast keys against a straightforward reference (#17.4).

The reference path below is the plain construction of the keys, written out independently of
:mod:`grammar_evo.mesh.isomorphism`: the edge graph built edge by edge with a subdividing
vertex per boundary edge, BLISS run afresh for every labelling, the anchor labellings written
row by row and deduplicated with numpy. The decoder shares one coloured graph between the
topology key and the anchored ones and builds the labellings sparsely; on random genomes of
the pillow and gridshell problems and of both scalable families the two must give the same
bytes.
"""

from functools import cache

import igraph
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import decode, delete_cleared
from grammar_evo.evaluators.anchoring import PlanAnchors, corner_assignment, features
from grammar_evo.grammar.density import reduce_density
from grammar_evo.mesh.isomorphism import anchored_key, canonical_key, design_keys
from grammar_evo.mesh.primitives import grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.test_density import reference_reduction


def reference_key(mesh: QuadMesh, labels=None) -> bytes:
    """The canonical key as first written: header, colours by canonical position, edges."""
    n = mesh.n_vertices
    colours = [1 if v in mesh.poles else 0 for v in range(n)]
    if labels is not None:
        colours = [
            c if lab == 0 else 3 + 2 * (int(lab) - 1) + c
            for c, lab in zip(colours, labels, strict=True)
        ]
    edges = []
    extra = n
    for u, v in mesh.edges:
        if (u, v) in mesh.boundary_edges:
            edges += [(u, extra), (extra, v)]
            colours.append(2)
            extra += 1
        else:
            edges.append((u, v))
    order_of = igraph.Graph(n=extra, edges=edges).canonical_permutation(color=colours)
    position = {vertex: p for p, vertex in enumerate(order_of)}
    relabelled = [0] * extra
    for vertex, colour in enumerate(colours):
        relabelled[position[vertex]] = colour
    canonical = sorted(tuple(sorted((position[a], position[b]))) for a, b in edges)
    return b"".join(
        (
            np.array([extra, len(edges)], dtype=np.int64).tobytes(),
            np.array(relabelled, dtype=np.int8).tobytes(),
            np.array(canonical, dtype=np.int32).tobytes(),
        )
    )


def reference_labellings(anchors, mesh: QuadMesh) -> np.ndarray:
    """The anchor labellings row by row, numpy's unique rows."""
    points = anchors.boundary.point(features(anchors.boundary))
    assigned = corner_assignment(mesh, anchors.boundary, anchors.corner_vertices, points)
    rows = np.zeros((len(anchors.symmetries), mesh.n_vertices), dtype=np.int64)
    for r, perm in enumerate(anchors.symmetries):
        for corner, v in enumerate(assigned):
            if len(assigned) <= 5:
                rows[r, v] |= 1 << perm[corner]
            else:
                rows[r, v] = 1 + perm[corner]
    return np.unique(rows, axis=0)


@cache
def problem(name: str, g: int | None):
    return get_problem(name) if g is None else get_problem(name, g=g)


PROBLEMS = [
    ("pillow", None),
    ("gridshell", None),
    ("scale", 12),
    ("scale", 16),
    ("scale_gridshell", 12),
    ("scale_gridshell", 16),
]


@pytest.mark.parametrize(("name", "g"), PROBLEMS)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_decoded_keys_match_the_reference(name, g, data):
    prob = problem(name, g)
    space = prob.space
    index = data.draw(st.integers(0, 2**space.n_genes - 1), label="genome")
    design = decode(space, index)
    mesh, reason = delete_cleared(space, design.genome)
    assert design.reason == reason
    if mesh is None:
        assert design.key is None and design.topology is None
        return
    reduced = reduce_density(mesh)
    assert reduced.faces == design.mesh.faces
    assert np.array_equal(reduced.vertices, design.mesh.vertices)
    assert design.topology == reference_key(reduced)
    anchors = PlanAnchors.of(prob.evaluator.config)
    rows = reference_labellings(anchors, reduced)
    assert np.array_equal(prob.evaluator.anchors(reduced), rows)
    assert design.key == min(reference_key(reduced, row) for row in rows)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "g"), [("pillow", None), ("scale", 12), ("scale_gridshell", 12)])
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_decoded_meshes_reduce_as_the_slow_reference(name, g, data):
    # the reduction of tests/test_density.py, every strip deleted in full at every step
    space = problem(name, g).space
    design = decode(space, data.draw(st.integers(0, 2**space.n_genes - 1), label="genome"))
    mesh, _ = delete_cleared(space, design.genome)
    if mesh is not None:
        reference = reference_reduction(mesh)
        assert design.mesh.faces == reference.faces
        assert np.array_equal(design.mesh.vertices, reference.vertices)


# genomes whose reduction deletes a strip that is not simple (its rungs share vertices), which
# reduce_density judges on the full mesh rather than in place
@pytest.mark.parametrize(
    ("name", "g", "index"), [("scale_gridshell", 12, 901), ("scale", 16, 37913)]
)
def test_a_strip_that_is_not_simple_is_judged_on_the_full_mesh(name, g, index):
    space = problem(name, g).space
    mesh, _ = delete_cleared(space, decode(space, index).genome)
    reference = reference_reduction(mesh)
    assert decode(space, index).mesh.faces == reference.faces


@pytest.mark.parametrize(
    "mesh", [grid(3, 2), grid(1, 1), pole_disc(5), grid(4, 4)], ids=["3x2", "1x1", "disc", "4x4"]
)
def test_keys_of_small_meshes_match_the_reference(mesh):
    rng = np.random.default_rng(3)
    rows = rng.integers(0, 4, (3, mesh.n_vertices))
    assert canonical_key(mesh) == reference_key(mesh)
    assert canonical_key(mesh, rows[0]) == reference_key(mesh, rows[0])
    plain, anchored = design_keys(mesh, rows)
    assert plain == reference_key(mesh)
    assert anchored == anchored_key(mesh, rows) == min(reference_key(mesh, r) for r in rows)
