"""The gridshell and pillow evaluators: validity, determinism, symmetry, failures."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from grammar_evo.evaluators import (
    Evaluation,
    GridshellConfig,
    GridshellEvaluator,
    PillowConfig,
    PillowEvaluator,
    pillow_config,
)
from grammar_evo.geometry.areas import tributary_areas
from grammar_evo.geometry.curves import Ellipse
from grammar_evo.geometry.relax import RelaxConfig
from grammar_evo.geometry.surface import pillow_patch
from grammar_evo.mesh.primitives import grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh

GRIDSHELL = GridshellEvaluator(GridshellConfig(target_faces=200))
PILLOW = PillowEvaluator(pillow_config(centre=(0.0, 0.0), target_faces=200))


def centred(mesh: QuadMesh, scale=(1.0, 1.0)) -> QuadMesh:
    xy = mesh.vertices[:, :2]
    xy = (xy - (xy.max(axis=0) + xy.min(axis=0)) / 2) * scale
    return mesh.with_vertices(np.column_stack([xy, np.zeros(len(xy))]))


def mirrored(mesh: QuadMesh) -> QuadMesh:
    """The design reflected in x = 0 (faces reversed to stay counter-clockwise)."""
    return QuadMesh(mesh.vertices * [-1.0, 1.0, 1.0], [tuple(reversed(f)) for f in mesh.faces])


def disc(k: int, radius: float, turn: float) -> QuadMesh:
    mesh = pole_disc(k, radius)
    c, s = np.cos(turn), np.sin(turn)
    xy = mesh.vertices[:, :2] @ np.array([[c, s], [-s, c]])
    return mesh.with_vertices(np.column_stack([xy, np.zeros(mesh.n_vertices)]))


GRID = centred(grid(3, 3, (15.0, 10.0)))
POLE = disc(6, 4.0, 0.0)  # (turned by 0.3 its 200-face relaxation drifts: not converged)


@pytest.mark.parametrize("mesh", [GRID, POLE], ids=["grid", "pole"])
def test_gridshell_runs_and_records_stages(mesh):
    e = GRIDSHELL.evaluate(mesh)
    assert e.valid and e.reason is None, e.reason
    assert set(e.metrics) == {"LP", "C", "D", "S", "W"}
    assert all(np.isfinite(v) and v > 0 for v in e.metrics.values())
    assert e.metrics["W"] <= 1e-4 and e.info["planarity"] == e.metrics["W"]
    assert list(e.timings) == ["densify", "relax", "fdm", "planarise", "metrics", "total"]
    assert e.info["relax_converged"]
    assert list(e.geometry) == ["dense", "relaxed", "form_found", "planarised"]
    assert e.dense is e.geometry["planarised"]
    assert e.info["fdm_residual"] < 1e-9
    assert e.dense.n_faces == mesh.n_faces * e.info["density"] ** 2


def test_gridshell_is_deterministic_and_symmetric():
    first, again = GRIDSHELL.evaluate(GRID), GRIDSHELL.evaluate(GRID)
    assert dict(first.metrics) == dict(again.metrics)
    # the mirror image of a design is the same design: same metrics
    image = GRIDSHELL.evaluate(mirrored(GRID))
    for name in first.metrics:
        assert image.metrics[name] == pytest.approx(first.metrics[name], rel=1e-6, abs=1e-9)
    # a doubly symmetric design stands symmetric: its heights come in mirror pairs
    xyz = first.geometry["form_found"].vertices
    image_xyz = xyz * [-1.0, 1.0, 1.0]
    nearest = np.linalg.norm(image_xyz[:, None, :2] - xyz[None, :, :2], axis=2).argmin(axis=1)
    assert np.allclose(xyz[nearest, 2], xyz[:, 2], atol=1e-6)


def test_gridshell_invalid_design_gives_reason_not_exception():
    bad = GRID.with_vertices(GRID.vertices * [1.0, -1.0, 1.0])  # a mirror: clockwise faces
    xyz = GRID.vertices.copy()
    xyz[[0, 15]] = xyz[[15, 0]]  # two boundary corners swapped: out of order on the curve
    for design in (bad, GRID.with_vertices(xyz)):
        e = GRIDSHELL.evaluate(design)
        assert not e.valid and e.reason.startswith("relax:")
        assert all(np.isnan(v) for v in e.metrics.values())
        assert "total" in e.timings


def test_gridshell_folded_relaxation_is_invalid():
    # pinning the grid's corners on the ellipse folds the panels around them
    evaluator = GridshellEvaluator(GridshellConfig(target_faces=200, pin="corners"))
    e = evaluator.evaluate(centred(grid(4, 4, (15.0, 10.0))))
    assert not e.valid and "folded" in e.reason


def test_pillow_runs_on_grid_and_pole_designs():
    for mesh in (centred(grid(2, 2, (10.0, 10.0))), disc(4, 4.0, np.pi / 4)):
        e = PILLOW.evaluate(mesh)
        assert e.valid, e.reason
        assert set(e.metrics) == {"L", "E_M", "E_P"}
        assert all(np.isfinite(v) and v > 0 for v in e.metrics.values())
        assert len(e.info["supports"]) == 4
        lifted = e.geometry["lifted"]
        assert np.allclose(lifted.vertices[e.info["supports"], 2], 0.0)
        nodes, shares = e.info["load_nodes"][0], np.array(e.info["load_shares"][0])
        assert shares.sum() == pytest.approx(1.0) and np.all(shares > 0)
        assert np.allclose(shares @ lifted.vertices[nodes, :2], 0.0, atol=1e-9)


def test_pillow_symmetric_design_gives_symmetric_energies():
    design = centred(grid(2, 2, (10.0, 10.0)))
    first = PILLOW.evaluate(design)
    image = PILLOW.evaluate(mirrored(design))
    for name in first.metrics:
        assert image.metrics[name] == pytest.approx(first.metrics[name], rel=1e-6)
    assert dict(PILLOW.evaluate(design).metrics) == dict(first.metrics)


def test_pillow_default_tolerance_keeps_energies_within_a_millionth():
    # the default second-order tolerance (1e-6) against a fully converged analysis
    tight = PillowEvaluator(
        pillow_config(
            centre=(0.0, 0.0), target_faces=200, analysis_tol=1e-12, analysis_max_iter=500
        )
    )
    for mesh in (centred(grid(2, 2, (10.0, 10.0))), disc(4, 4.0, np.pi / 4)):
        loose, exact = PILLOW.evaluate(mesh), tight.evaluate(mesh)
        for name in ("E_M", "E_P"):
            assert loose.metrics[name] == pytest.approx(exact.metrics[name], rel=1e-6)
        assert sum(loose.info["analysis_iterations"]) < sum(exact.info["analysis_iterations"])


def test_pillow_buckling_is_invalid_with_reason():
    crushing = PillowEvaluator(pillow_config(centre=(0.0, 0.0), target_faces=200, point_load=1e9))
    e = crushing.evaluate(centred(grid(2, 2, (10.0, 10.0))))
    assert not e.valid and e.reason.startswith("frame:")


def test_pillow_needs_corners():
    evaluator = PillowEvaluator(
        PillowConfig(
            boundary=Ellipse(5.0, 5.0),
            target_faces=100,
            surface=pillow_patch(10.0, 2.0, (-5.0, -5.0)),
        )
    )
    e = evaluator.evaluate(disc(5, 2.0, 0.1))
    assert not e.valid and "no corners" in e.reason


def test_explicit_corner_vertices_reach_the_supports():
    design = centred(grid(2, 2, (10.0, 10.0)))
    corners = (0, 6, 8, 2)  # the grid's corners, counter-clockwise from (-5, -5)
    evaluator = PillowEvaluator(
        pillow_config(
            centre=(0.0, 0.0), target_faces=100, relax=RelaxConfig(corner_vertices=corners)
        )
    )
    e = evaluator.evaluate(design)
    # the supports are a set of nodes (listed in increasing order): the four corners
    assert e.valid and e.info["supports"] == sorted(corners)


def test_evaluators_and_evaluations_pickle():
    # search workers receive the evaluator and send evaluations back
    design = centred(grid(2, 2, (10.0, 10.0)))
    evaluator = pickle.loads(pickle.dumps(PILLOW))
    e = evaluator.evaluate(design)
    back = pickle.loads(pickle.dumps(e))
    assert dict(back.metrics) == dict(PILLOW.evaluate(design).metrics) == dict(e.metrics)
    assert list(back.geometry) == list(e.geometry)
    assert np.array_equal(back.dense.vertices, e.dense.vertices)
    assert not back.dense.vertices.flags.writeable


def test_evaluation_api():
    e = GRIDSHELL(GRID)
    assert isinstance(e, Evaluation)
    assert e.objectives(["S", "LP"]).tolist() == [e.metrics["S"], e.metrics["LP"]]
    with pytest.raises(KeyError, match="no metric"):
        e.objectives(["E_M"])
    with pytest.raises(TypeError, match="QuadMesh"):
        GRIDSHELL.evaluate("not a mesh")
    with pytest.raises(ValueError, match="pin"):
        GridshellConfig(pin="all")


def test_gridshell_is_form_found_to_the_target_rise():
    config = GridshellConfig(target_faces=200, load=1.0, rise=2.5)
    e = GridshellEvaluator(config).evaluate(GRID)
    found = e.geometry["form_found"]
    assert found.vertices[:, 2].max() == pytest.approx(2.5, rel=1e-12)
    # the loads are the load per m² of plan times the projected tributary areas of the form
    # found, read back from its equilibrium: p_v = -Σ_e q (z_w - z_v) at the free vertices
    q = e.info["force_density"]
    z = found.vertices[:, 2]
    u, v = found.edges.T
    pull = np.bincount(u, q * (z[v] - z[u]), found.n_vertices) + np.bincount(
        v, q * (z[u] - z[v]), found.n_vertices
    )
    free = ~found.boundary_mask
    expected = tributary_areas(found.vertices, found.faces, projected=True)
    assert np.allclose(-pull[free], 1.0 * expected[free], rtol=1e-9, atol=1e-12)
    # a load twice as heavy finds the same form with twice the force density: LP doubles
    heavy = GridshellEvaluator(GridshellConfig(target_faces=200, load=2.0, rise=2.5))
    h = heavy.evaluate(GRID)
    assert np.allclose(h.geometry["form_found"].vertices, found.vertices, atol=1e-9)
    assert h.metrics["LP"] == pytest.approx(2 * e.metrics["LP"], rel=1e-9)
    for name in ("C", "D", "S", "W"):
        assert h.metrics[name] == pytest.approx(e.metrics[name], rel=1e-6, abs=1e-12)
    # without a rise the force density is the one given
    fixed_q = GridshellEvaluator(GridshellConfig(target_faces=200, rise=None, force_density=3.0))
    assert fixed_q.evaluate(GRID).info["force_density"] == 3.0
    with pytest.raises(ValueError, match="rise"):
        GridshellConfig(rise=-1.0)


def test_relaxation_budget_spent_is_a_stable_invalid_reason():
    evaluator = GridshellEvaluator(
        GridshellConfig(target_faces=200, relax=RelaxConfig(iterations=2))
    )
    for design in (GRID, POLE):
        e = evaluator.evaluate(design)
        assert not e.valid
        assert e.reason == "relax: relaxation did not reach its tolerance in 2 iterations"


def test_pillow_point_load_on_a_node_and_in_a_face():
    # the pole of a centred disc is a node at the load point: it takes all the load
    pole = disc(4, 4.0, np.pi / 4)
    e = PILLOW.evaluate(pole)
    assert e.valid, e.reason
    lifted = e.geometry["lifted"]
    assert e.info["load_nodes"] == [
        [int(np.argmin(np.linalg.norm(lifted.vertices[:, :2], axis=1)))]
    ]
    assert e.info["load_shares"] == [[1.0]]
    # off a node, the load is shared by the four corners of the face it falls in
    offset = PillowEvaluator(dataclasses.replace(PILLOW.config, point_loads=((2.1, 1.3, 100e3),)))
    e = offset.evaluate(pole)
    nodes, shares = e.info["load_nodes"][0], np.array(e.info["load_shares"][0])
    assert len(nodes) == 4 and shares.sum() == pytest.approx(1.0)
    assert np.allclose(shares @ e.geometry["lifted"].vertices[nodes, :2], [2.1, 1.3])


def test_pillow_point_load_energy_is_continuous_in_the_load_point():
    # either side of the midpoint of an edge from the centre pole: shared by shape functions
    # the energy barely changes (a nearest-node load would jump from one node to the other)
    pole = disc(4, 4.0, np.pi / 4)
    lifted = PILLOW.evaluate(pole).geometry["lifted"]
    a = int(np.argmin(np.linalg.norm(lifted.vertices[:, :2], axis=1)))
    edge = lifted.edges[(lifted.edges == a).any(axis=1)][0]
    b = int(edge[0] if edge[1] == a else edge[1])
    middle = lifted.vertices[[a, b], :2].mean(axis=0)
    side = 1e-6 * (lifted.vertices[b, :2] - lifted.vertices[a, :2])
    energies = [
        PillowEvaluator(dataclasses.replace(PILLOW.config, point_loads=((*(middle + s), 100e3),)))
        .evaluate(pole)
        .metrics["E_P"]
        for s in (-side, side)
    ]
    at_nodes = [
        PillowEvaluator(
            dataclasses.replace(PILLOW.config, point_loads=((*lifted.vertices[v, :2], 100e3),))
        )
        .evaluate(pole)
        .metrics["E_P"]
        for v in (a, b)
    ]
    assert abs(at_nodes[0] - at_nodes[1]) > 1e-2 * at_nodes[0]
    assert energies[0] == pytest.approx(energies[1], rel=1e-4)


def _paper_curvature(xyz: np.ndarray, faces) -> float:
    """C = Σ A_f C_f / Σ A_f with C_f = 2 dL / (L1 + L2), dL the shortest distance between
    the diagonals (section 3.1), written out here independently of geometry.metrics."""
    total = weighted = 0.0
    for a, b, c, d in np.asarray(faces):
        p, q, r, s = xyz[a], xyz[b], xyz[c], xyz[d]
        u, v = r - p, s - q  # the two diagonals
        n = np.cross(u, v)
        gap = abs(np.dot(q - p, n)) / np.linalg.norm(n)
        area = 0.5 * np.linalg.norm(n)
        total += area
        weighted += area * 2 * gap / (np.linalg.norm(u) + np.linalg.norm(v))
    return weighted / total


def test_gridshell_curvature_is_the_form_found_panels_curvature():
    # planarised to 0.1 mm, the panels keep no curvature worth ranking; C is the curvature
    # the planarisation removes: the paper's formula on the form-found mesh
    e = GRIDSHELL.evaluate(GRID)
    found = e.geometry["form_found"]
    assert e.metrics["C"] == pytest.approx(_paper_curvature(found.vertices, found.faces), rel=1e-9)
    flat = e.geometry["planarised"]
    assert _paper_curvature(flat.vertices, flat.faces) < 1e-3 * e.metrics["C"]
