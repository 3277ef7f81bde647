"""Design keys tell designs apart as the evaluator sees them (#16.1): one 2 x 2 grid placed on
the pillow's square in different ways, checked against the evaluator's own metrics (an
independent judge), and the problem's symmetries derived by hand for squares and rectangles."""

import itertools

import numpy as np
import pytest

from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace, as_genome, decode
from grammar_evo.errors import GeometryError
from grammar_evo.evaluators import PillowEvaluator, pillow_config
from grammar_evo.evaluators.anchoring import problem_symmetries
from grammar_evo.geometry.corners import assign_corners
from grammar_evo.geometry.curves import Ellipse, rectangle, square
from grammar_evo.mesh.isomorphism import anchored_key, canonical_key
from grammar_evo.mesh.primitives import grid
from grammar_evo.mesh.quadmesh import QuadMesh

# grid(2, 2) on [-5, 5]^2: vertex 3 i + j at (-5 + 5 i, -5 + 5 j); boundary loop
# 0 3 6 7 8 5 2 1 (corners 0, 6, 8, 2)
NATURAL = {
    0: (-5, -5),
    1: (-5, 0),
    2: (-5, 5),
    3: (0, -5),
    4: (0, 0),
    5: (0, 5),
    6: (5, -5),
    7: (5, 0),
    8: (5, 5),
}
# the side middles 3, 7, 5, 1 on the square's corners (a diamond)
DIAMOND = {
    0: (-5, 0),
    1: (-5, 5),
    2: (0, 5),
    3: (-5, -5),
    4: (0, 0),
    5: (5, 5),
    6: (0, -5),
    7: (5, -5),
    8: (5, 0),
}
# mesh corners 0, 6, 8 and side middle 1 on the square's corners: corner 2 on the top side
SHIFTED = {
    0: (-5, -5),
    1: (-5, 5),
    2: (-1.5, 5),
    3: (0, -5),
    4: (0, 0),
    5: (2.5, 5),
    6: (5, -5),
    7: (5, 0),
    8: (5, 5),
}


def placed(positions, rotation=0, relabel=None):
    """grid(2, 2) with ``positions`` turned by ``rotation`` quarter turns, its vertices
    renumbered by ``relabel`` (old -> new)."""
    g = grid(2, 2)
    c, s = np.cos(rotation * np.pi / 2), np.sin(rotation * np.pi / 2)
    xy = np.array([positions[v] for v in range(9)], dtype=float) @ np.array([[c, -s], [s, c]]).T
    perm = list(range(9)) if relabel is None else relabel
    xyz = np.zeros((9, 3))
    xyz[perm, :2] = xy
    return QuadMesh(xyz, [tuple(perm[v] for v in f) for f in g.faces])


def evaluator(load_point=(0.0, 0.0)):
    config = pillow_config(
        span=10.0, centre=(0.0, 0.0), target_faces=64, second_order=False, reject_concave=False
    )
    loads = ((*load_point, 100e3),)
    return PillowEvaluator(type(config)(**{**config.__dict__, "point_loads": loads}))


def key(ev, mesh):
    return anchored_key(mesh, ev.anchors(mesh))


def spread(a, b):
    x, y = (np.array(list(e.metrics.values())) for e in (a, b))
    return float(np.max(np.abs(x - y) / np.abs(x).max(initial=1e-300)))


RELABEL = [4, 7, 1, 8, 0, 2, 5, 3, 6]


def test_placements_of_one_topology_are_separate_designs_as_the_evaluator_sees_them():
    ev = evaluator()
    meshes = {
        name: placed(p)
        for name, p in (("natural", NATURAL), ("diamond", DIAMOND), ("shifted", SHIFTED))
    }
    # the same structure drawn turned and numbered otherwise
    meshes["shifted, turned"] = placed(SHIFTED, rotation=1, relabel=RELABEL)
    evaluations = {n: ev.evaluate(m) for n, m in meshes.items()}
    assert all(e.valid for e in evaluations.values())
    keys = {n: key(ev, m) for n, m in meshes.items()}
    assert len({canonical_key(m) for m in meshes.values()}) == 1  # one isomorphism class
    assert len({keys["natural"], keys["diamond"], keys["shifted"]}) == 3
    assert keys["shifted, turned"] == keys["shifted"]
    assert spread(evaluations["shifted"], evaluations["shifted, turned"]) < 1e-6
    for a, b in (("natural", "diamond"), ("natural", "shifted"), ("diamond", "shifted")):
        assert spread(evaluations[a], evaluations[b]) > 1e-2


def test_a_load_off_centre_leaves_fewer_symmetries_and_splits_turned_placements():
    ev = evaluator(load_point=(2.0, 1.0))  # no plan symmetry of the square keeps it
    a, b = placed(SHIFTED), placed(SHIFTED, rotation=1, relabel=RELABEL)
    assert key(ev, a) != key(ev, b)
    assert spread(ev.evaluate(a), ev.evaluate(b)) > 1e-2


@pytest.mark.parametrize(
    "load_point, expected",
    [
        ((5.0, 5.0), 8),  # the square's dihedral group D4
        ((7.0, 5.0), 2),  # on the mirror y = 5: identity and that mirror
        ((7.0, 7.0), 2),  # on the diagonal mirror
        ((6.0, 8.0), 1),
        (None, 8),
    ],
)
def test_symmetries_of_a_square_keep_the_load_point(load_point, expected):
    perms = problem_symmetries(square(10.0), load_point)
    assert len(perms) == expected
    assert perms[0] == (0, 1, 2, 3)
    assert all(sorted(p) == [0, 1, 2, 3] for p in perms)


def test_support_points_keep_only_the_symmetries_mapping_them_onto_themselves():
    # supports near two opposite corners of the square [0, 10]^2: the diagonal through them,
    # the other diagonal and the half turn keep the pair; quarter turns and side mirrors do not
    perms = problem_symmetries(square(10.0), (5.0, 5.0), support_points=[(1.0, 1.0), (9.0, 9.0)])
    assert len(perms) == 4


def test_symmetries_of_a_rectangle_are_its_two_mirrors_and_half_turn():
    perms = set(problem_symmetries(rectangle(15.0, 10.0)))
    # corners counter-clockwise from (0, 0): a half turn swaps opposite corners, the mirrors
    # swap the corners of each short side or of each long side
    assert perms == {(0, 1, 2, 3), (2, 3, 0, 1), (1, 0, 3, 2), (3, 2, 1, 0)}


def test_anchored_keys_refine_the_topology_and_zero_labels_change_nothing():
    g = grid(2, 1)  # vertices 0 2 4 bottom, 1 3 5 top
    assert anchored_key(g, np.zeros((1, 6), dtype=int)) == canonical_key(g)
    assert anchored_key(g, None) == canonical_key(g)
    corner, middle = np.eye(6, dtype=int)[[5]], np.eye(6, dtype=int)[[2]]
    assert anchored_key(g, corner) != anchored_key(g, middle)
    with pytest.raises(ValueError, match="vertex 3 has label 99"):
        canonical_key(g, np.array([0, 0, 0, 99, 0, 0]))


def test_bad_labellings_are_named_by_the_first_labelling_at_fault():
    g = grid(2, 1)  # 6 vertices
    rows = np.array([[0, 0, 0, 0, 0, 0], [0, 70, 0, 0, 0, 0], [0, 0, -1, 0, 0, 0]])
    # the second row is the first at fault, at its vertex 1; the third's vertex 2 comes later
    with pytest.raises(ValueError, match="vertex 1 has label 70"):
        anchored_key(g, rows)
    with pytest.raises(ValueError, match=r"6 integers \(one per vertex\), got shape \(5,\)"):
        anchored_key(g, np.zeros((2, 5), dtype=int))
    with pytest.raises(ValueError, match=r"got shape \(1, 6\)"):
        canonical_key(g, np.zeros((1, 6), dtype=int))  # one labelling, not a table of them


def test_a_problem_decodes_to_design_keys_and_keeps_the_topology():
    ev = evaluator()
    mesh = placed(DIAMOND)
    problem = DesignProblem("p", DesignSpace(mesh, tuple((s,) for s in range(4))), ev, ("L",))
    design = decode(problem.space, (True,) * 4)  # density reduced to one quad
    assert design.topology == canonical_key(design.mesh) == canonical_key(grid(1, 1))
    assert design.key == key(ev, design.mesh) != design.topology
    plain = decode(DesignSpace(mesh, tuple((s,) for s in range(4))), (True,) * 4)
    assert plain.key == plain.topology == design.topology


def test_corners_sharing_a_closest_vertex_take_distinct_ones_in_order():
    # the diamond of one quad with its right vertex further out is closest to both right
    # corners: the top-right corner takes the top vertex instead, the order kept
    corners = np.array([(-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0)])
    loop = np.array([(0.0, -1.0), (1.2, 0.0), (0.0, 1.0), (-1.0, 0.0)])
    assert assign_corners(loop, corners).tolist() == [0, 1, 2, 3]
    # where the closest ones are distinct they are kept, even if another choice is cheaper
    near = np.array([(-4.0, -5.0), (0.0, -5.0), (4.0, -5.0), (5.0, 4.0), (-5.0, 4.0)])
    assert assign_corners(near, corners).tolist() == [0, 2, 3, 4]
    # on a 12-vertex loop crowded to the left, the cheapest ordered choice (by hand: the
    # rightmost three spread over the right corners)
    angles = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    crowd = np.column_stack([-3.0 + np.cos(angles), np.sin(angles)])
    chosen = assign_corners(crowd, corners)
    assert len(set(chosen.tolist())) == 4
    steps = (np.roll(chosen, -1) - chosen) % 12
    assert steps.sum() == 12  # once round the loop: in order

    def cost(c):
        return np.sum((crowd[list(c)] - corners) ** 2)

    # every choice in order: 4 of the 12 (sorted), the first corner on any of them
    best = min(cost(np.roll(c, -r)) for c in itertools.combinations(range(12), 4) for r in range(4))
    assert cost(chosen) == pytest.approx(best)
    with pytest.raises(GeometryError, match="3 coarse vertices for the 4 corners"):
        assign_corners(loop[:3], corners)


def test_a_design_whose_closest_vertices_collide_is_evaluated():
    ev = evaluator()
    mesh = QuadMesh(
        np.column_stack([[0.0, 1.2, 0.0, -1.0], [-1.0, 0.0, 1.0, 0.0], np.zeros(4)]), [(0, 1, 2, 3)]
    )
    evaluation = ev.evaluate(mesh)
    assert evaluation.valid
    # every vertex of the quad takes one corner: the natural quad, the same structure
    square_quad = QuadMesh([(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)], [(0, 1, 2, 3)])
    assert key(ev, mesh) == key(ev, square_quad)
    assert spread(evaluation, ev.evaluate(square_quad)) < 1e-6


@pytest.mark.slow
def test_on_the_gridshell_ellipse_design_keys_agree_with_the_evaluations():
    # no corners hold the pattern: the relaxation keeps the turn against the ellipse's axes
    # it starts with, which the axis ends' labels tell apart; the evaluator is the judge
    from problems.catalog import build_gridshell

    problem = build_gridshell()
    by_topology = {}
    for i in range(2**problem.space.n_genes):
        design = decode(problem.space, as_genome(i, problem.space.n_genes))
        if design.key is not None:
            by_topology.setdefault(design.topology, {}).setdefault(design.key, []).append(design)
    split = 0
    for keys in by_topology.values():
        lps = []
        for designs in keys.values():
            values = [problem.evaluator.evaluate(d.mesh).metrics["LP"] for d in designs]
            assert np.ptp(values) <= 1e-6 * max(values)
            lps.append(values[0])
        if len(lps) > 1:
            split += 1
            assert np.ptp(lps) > 1e-2 * max(lps)
    assert split >= 1


def test_an_ellipse_has_the_symmetries_of_its_axes():
    # the long axis's two ends: kept or swapped (both mirrors and the half turn do one of them)
    assert set(problem_symmetries(Ellipse(7.5, 5.0))) == {(0, 1), (1, 0)}
    assert set(problem_symmetries(Ellipse(5.0, 7.5, centre=(1.0, 2.0)))) == {(0, 1), (1, 0)}
    # a load off the long axis leaves only the mirror about it: the ends are kept
    assert problem_symmetries(Ellipse(7.5, 5.0), load_point=(1.0, 0.0)) == ((0, 1),)
