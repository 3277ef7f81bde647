"""Point loads and support points in the evaluators: nodal shares worked out by hand, the
gridshell's form finding against an independent solve of the force-density equations,
supports at coordinates, several point loads in the pillow's point-load case, and the
problem symmetries they leave."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from grammar_evo.errors import GeometryError
from grammar_evo.evaluators import GridshellConfig, GridshellEvaluator, PillowEvaluator
from grammar_evo.evaluators.anchoring import PlanAnchors, problem_symmetries
from grammar_evo.evaluators.gridshell import form_find
from grammar_evo.evaluators.pillow import pillow_config
from grammar_evo.geometry.curves import Ellipse, square
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.geometry.loads import check_point_loads, nodal_point_loads
from grammar_evo.mesh.primitives import grid

N = 4  # cells a side of the unit grid below


def unit_grid(n: int = N) -> tuple[DenseMesh, list[tuple[int, int]]]:
    """An n x n grid of unit squares in plan, vertex ``i * (n + 1) + j`` at ``(i, j)``, and
    its edges."""
    xyz = [(i, j, 0.0) for i in range(n + 1) for j in range(n + 1)]
    index = {(i, j): i * (n + 1) + j for i in range(n + 1) for j in range(n + 1)}
    faces = [
        (index[i, j], index[i + 1, j], index[i + 1, j + 1], index[i, j + 1])
        for i in range(n)
        for j in range(n)
    ]
    edges = [(index[i, j], index[i + 1, j]) for i in range(n) for j in range(n + 1)]
    edges += [(index[i, j], index[i, j + 1]) for i in range(n + 1) for j in range(n)]
    return DenseMesh.from_polygons(xyz, faces), edges


def test_a_load_at_a_face_centre_gives_each_corner_a_quarter_and_loads_add_up():
    mesh, _ = unit_grid()
    # the face [1, 2] x [1, 2] has corners 6, 11, 12, 7; vertex 12 is at (2, 2)
    forces, nodes, shares = nodal_point_loads(mesh, [(1.5, 1.5, 8.0), (2.0, 2.0, 3.0)])
    expected = np.zeros(mesh.n_vertices)
    expected[[6, 7, 11, 12]] = 2.0
    expected[12] += 3.0  # the load on a node goes to it alone
    assert np.allclose(forces, expected)
    assert sorted(nodes[0].tolist()) == [6, 7, 11, 12] and np.allclose(shares[0], 0.25)
    assert nodes[1].tolist() == [12] and shares[1].tolist() == [1.0]


def test_a_point_load_off_the_mesh_names_its_index():
    mesh, _ = unit_grid()
    with pytest.raises(GeometryError, match="point load 1: the point load at"):
        nodal_point_loads(mesh, [(1.0, 1.0, 1.0), (7.0, 1.0, 1.0)])


@pytest.mark.parametrize("load", [(1.0, 1.0, float("nan")), (1.0, 1.0), (1.0, np.inf, 2.0)])
def test_point_loads_must_be_three_finite_numbers(load):
    with pytest.raises(ValueError, match=r"point_loads\[1\] must be three finite numbers"):
        check_point_loads([(0.0, 0.0, 1.0), load])


def independent_heights(edges, n_vertices, fixed, p, q):
    """Heights of the force-density equations ``sum_j q (z_j - z_i) + p_i = 0`` at the free
    vertices, ``z = 0`` at the fixed ones, by a dense numpy solve."""
    lap = np.zeros((n_vertices, n_vertices))
    for a, b in edges:
        lap[a, a] += q
        lap[b, b] += q
        lap[a, b] -= q
        lap[b, a] -= q
    free = ~fixed
    z = np.zeros(n_vertices)
    z[free] = np.linalg.solve(lap[np.ix_(free, free)], p[free])
    return z


@pytest.mark.parametrize("rise", [None, 1.0])
def test_form_finding_with_a_point_load_matches_an_independent_solve(rise):
    mesh, edges = unit_grid()
    boundary = np.array([i in (0, N) or j in (0, N) for i in range(N + 1) for j in range(N + 1)])
    q = 2.0
    # an area load of 0.5 per m²: every interior vertex has a unit tributary area; 8 kN at the
    # centre of face [1, 2]^2 gives its four corners 2 kN each
    p = np.where(boundary, 0.0, 0.5)
    p[[6, 7, 11, 12]] += 2.0
    z = independent_heights(edges, mesh.n_vertices, boundary, p, q)
    if rise is not None:
        q = q * z.max() / rise  # the force density that gives the rise
        z = z / z.max() * rise
    # the regular grid is its own unloaded plan equilibrium: lengths from the heights alone
    lengths2 = np.array([1.0 + (z[a] - z[b]) ** 2 for a, b in edges])
    found, q_found = form_find(mesh, 0.5, rise, 2.0, [(1.5, 1.5, 8.0)])
    assert q_found == pytest.approx(q, rel=1e-12)
    assert np.allclose(found.mesh.vertices[:, 2], z, atol=1e-12)
    assert np.allclose(found.mesh.vertices[:, :2], mesh.vertices[:, :2], atol=1e-12)
    assert found.load_path == pytest.approx(q * lengths2.sum(), rel=1e-12)


def test_form_finding_holds_a_fixed_interior_vertex():
    mesh, edges = unit_grid()
    fixed = mesh.boundary_mask.copy()
    fixed[12] = True  # a column under the centre
    p = np.where(fixed, 0.0, 1.0)
    z = independent_heights(edges, mesh.n_vertices, fixed, p, 1.0)
    found, _ = form_find(mesh, 1.0, None, 1.0, (), fixed)
    assert found.mesh.vertices[12, 2] == 0.0
    assert np.allclose(found.mesh.vertices[:, 2], z, atol=1e-12)


def centred(mesh):
    return mesh.with_vertices(mesh.vertices - [5.0, 5.0, 0.0])


GRIDSHELL = GridshellConfig(target_faces=64, boundary=Ellipse(5.0, 5.0))


def test_gridshell_support_point_fixes_exactly_the_nearest_vertex():
    design = centred(grid(2, 2, (10.0, 10.0)))
    plain = GridshellEvaluator(GRIDSHELL).evaluate(design)
    config = dataclasses.replace(GRIDSHELL, support_points=((1.2, 0.9),))
    e = GridshellEvaluator(config).evaluate(design)
    assert plain.valid and e.valid, (plain.reason, e.reason)
    plan = e.geometry["relaxed"]
    nearest = int(np.argmin(np.linalg.norm(plan.vertices[:, :2] - [1.2, 0.9], axis=1)))
    assert not plan.boundary_mask[nearest]
    assert set(e.info["supports"]) == set(plan.boundary_vertices.tolist()) | {nearest}
    found = e.geometry["form_found"].vertices
    assert found[nearest, 2] == 0.0 and plain.geometry["form_found"].vertices[nearest, 2] > 0.1
    # the same rise on a column takes less load path than spanning over it
    assert e.metrics["LP"] < plain.metrics["LP"]


def test_gridshell_support_point_no_vertex_is_near_makes_the_design_invalid():
    config = dataclasses.replace(GRIDSHELL, support_points=((1.2, 0.9),), support_tolerance=0.01)
    e = GridshellEvaluator(config).evaluate(centred(grid(2, 2, (10.0, 10.0))))
    assert not e.valid
    assert e.reason.startswith("fdm: support point 0 at (1.2, 0.9) has no node within 0.01")


def test_gridshell_point_loads_join_the_area_load():
    design = centred(grid(2, 2, (10.0, 10.0)))
    plain = GridshellEvaluator(dataclasses.replace(GRIDSHELL, rise=None)).evaluate(design)
    loaded_config = dataclasses.replace(GRIDSHELL, rise=None, point_loads=((0.0, 0.0, 50.0),))
    loaded = GridshellEvaluator(loaded_config).evaluate(design)
    assert plain.valid and loaded.valid
    flat = loaded.geometry["form_found"]
    nodes, shares = loaded.info["load_nodes"][0], np.array(loaded.info["load_shares"][0])
    # the centre of the symmetric design is a node of its plan: it takes all 50 kN
    assert shares.tolist() == [1.0]
    assert np.linalg.norm(flat.vertices[nodes[0], :2]) < 1e-9
    # with a fixed force density the heights grow with the load, so does the load path
    z = loaded.geometry["form_found"].vertices[:, 2]
    assert np.all(z >= plain.geometry["form_found"].vertices[:, 2] - 1e-12)
    assert loaded.metrics["LP"] > plain.metrics["LP"]


PILLOW = pillow_config(centre=(0.0, 0.0), target_faces=64, second_order=False)


def test_pillow_point_loads_act_together_in_one_load_case():
    design = centred(grid(2, 2, (10.0, 10.0)))
    one = PillowEvaluator(PILLOW).evaluate(design)
    pair = dataclasses.replace(PILLOW, point_loads=((0.0, 0.0, 100e3), (0.0, 0.0, 100e3)))
    two = PillowEvaluator(pair).evaluate(design)
    assert one.valid and two.valid
    # linear analysis: twice the force at the same point, four times the strain energy
    assert two.metrics["E_P"] == pytest.approx(4.0 * one.metrics["E_P"], rel=1e-9)
    assert two.metrics["E_M"] == one.metrics["E_M"]


def test_pillow_support_points_add_to_the_corners():
    design = centred(grid(2, 2, (10.0, 10.0)))
    corners = PillowEvaluator(PILLOW).evaluate(design)
    column = PillowEvaluator(dataclasses.replace(PILLOW, support_points=((2.5, 2.5),)))
    e = column.evaluate(design)
    assert e.valid, e.reason
    lifted = e.geometry["lifted"]
    nearest = int(np.argmin(np.linalg.norm(lifted.vertices[:, :2] - [2.5, 2.5], axis=1)))
    assert e.info["supports"] == sorted({*corners.info["supports"], nearest})
    assert e.metrics["E_P"] < corners.metrics["E_P"]


def test_pillow_needs_a_point_load():
    with pytest.raises(ValueError, match="needs at least one point load"):
        dataclasses.replace(PILLOW, point_loads=())


def test_point_loads_keep_only_the_symmetries_mapping_them_onto_loads_of_their_force():
    # on the square [0, 10]^2: two loads on the line y = 5, at x = 2 and 8. The identity,
    # the mirror about y = 5 (fixing both), the mirror about x = 5 and the half turn
    # (swapping them) map the pair onto itself; with different forces only the first two
    same = problem_symmetries(square(10.0), point_loads=[(2.0, 5.0, 1.0), (8.0, 5.0, 1.0)])
    assert len(same) == 4
    differ = problem_symmetries(square(10.0), point_loads=[(2.0, 5.0, 1.0), (8.0, 5.0, 2.0)])
    assert len(differ) == 2
    # the evaluator's config carries them to the design key's anchoring
    config = pillow_config(point_loads=((2.0, 5.0, 1.0), (8.0, 5.0, 2.0)))
    assert PlanAnchors.of(config).symmetries == differ


@pytest.mark.parametrize(
    "options, expected",
    [
        ({"point_loads": ((0.0, 0.0, np.inf),)}, r"point_loads\[0\] must be three finite"),
        ({"support_points": ((0.0, 0.0), (0.0, np.nan))}, r"support_points\[1\] must be a finite"),
        ({"support_points": ((0.0, 0.0),), "support_tolerance": 0.0}, "support_tolerance must"),
    ],
)
def test_evaluator_configs_refuse_bad_points(options, expected):
    for config in (GRIDSHELL, PILLOW):
        with pytest.raises(ValueError, match=expected):
            dataclasses.replace(config, **options)
