"""Meshes with holes through the evaluation pipeline: each boundary stays on its own curve
(the outer one sliding on the plan, the inner one sliding on its outline where the problem
gives one, as a config does, else where it is), the form finding fixes every boundary, the
planarisation and the frame keep them."""

from __future__ import annotations

import numpy as np
import pytest

from grammar_evo.errors import ConfigError
from grammar_evo.evaluators import GridshellConfig, GridshellEvaluator
from grammar_evo.geometry.curves import rectangle
from grammar_evo.mesh.io import write_compas_json
from grammar_evo.spec import build_problem, parse_problem_spec
from problems.courtyard import COMMON, build


@pytest.fixture(scope="module")
def ring():
    """The ten quads around a 4 m x 3 m opening in a 12 m x 8 m rectangle, with a ring
    along the outside: no face wraps a corner of the opening."""
    return build((COMMON,))


def on_rectangle(xy: np.ndarray, hx: float, hy: float) -> bool:
    return bool(
        np.all(np.isclose(np.abs(xy[:, 0]), hx) | np.isclose(np.abs(xy[:, 1]), hy))
        and np.all(np.abs(xy[:, 0]) <= hx + 1e-9)
        and np.all(np.abs(xy[:, 1]) <= hy + 1e-9)
    )


def test_gridshell_with_a_hole(ring):
    config = GridshellConfig(
        target_faces=120, boundary=rectangle(12.0, 8.0, (-6.0, -4.0)), reject_concave=False
    )
    evaluation = GridshellEvaluator(config).evaluate(ring)
    assert evaluation.valid, evaluation.reason
    for stage in ("dense", "relaxed", "form_found", "planarised"):
        mesh = evaluation.geometry[stage]
        loops = sorted(mesh.boundary_loops, key=len)
        assert len(loops) == 2
        # the opening on its rectangle, the outside on its own, both on the ground
        assert on_rectangle(mesh.vertices[loops[0], :2], 2.0, 1.5), stage
        assert on_rectangle(mesh.vertices[loops[1], :2], 6.0, 4.0), stage
        assert np.allclose(mesh.vertices[np.concatenate(loops), 2], 0.0, atol=1e-6), stage
    # the form found rises between the two boundaries (the default target rise)
    assert evaluation.geometry["form_found"].vertices[:, 2].max() == pytest.approx(
        config.rise, rel=1e-6
    )


def test_pillow_with_a_hole_needs_its_point_load_on_the_roof(ring, tmp_path):
    write_compas_json(ring, tmp_path / "ring.json")
    section = {
        "name": "ring",
        "supermesh": str(tmp_path / "ring.json"),
        "evaluator": "pillow",
        "target_faces": 120,
        "boundary": {"kind": "mesh"},
        "structure": {"second_order": False},
    }
    # the default point load, at the centre, would fall into the opening for every design
    with pytest.raises(
        ConfigError,
        match=r"point_loads \(default: the centre\): the point "
        r"\(0, 0\) is not on the roof",
    ):
        build_problem(parse_problem_spec(section))
    section["structure"]["point_loads"] = [[0.0, 2.75, 100.0]]
    problem = build_problem(parse_problem_spec(section))
    evaluation = problem.evaluator.evaluate(ring)
    assert evaluation.valid, evaluation.reason
    lifted = evaluation.geometry["lifted"]
    assert len(lifted.boundary_loops) == 2
    assert all(np.isfinite(v) and v > 0 for v in evaluation.metrics.values())


def test_an_opening_off_its_stated_place_is_refused(ring):
    from grammar_evo.geometry.curves import Polygon
    from grammar_evo.spec.meshes import check_holes

    opening = ((-2.0, -1.5), (2.0, -1.5), (2.0, 1.5), (-2.0, 1.5))
    check_holes(ring, [Polygon(opening)], 1e-9, "[problem.boundary]")
    shifted = Polygon(tuple((x + 0.5, y) for x, y in opening))  # half a metre to the right
    with pytest.raises(
        ConfigError,
        match=r"an inner boundary of the supermesh does not fit "
        r"the plan's hole: .* lies 0.5 off",
    ):
        check_holes(ring, [shifted], 0.1, "[problem.boundary]")


def test_pillow_supports_corners_loops_or_points(ring, tmp_path):
    write_compas_json(ring, tmp_path / "ring.json")

    def evaluate(**structure):
        section = {
            "name": "ring",
            "supermesh": str(tmp_path / "ring.json"),
            "evaluator": "pillow",
            "target_faces": 120,
            "boundary": {"kind": "mesh"},
            "structure": {"second_order": False, "point_loads": [[0.0, 2.75, 100.0]], **structure},
        }
        evaluation = build_problem(parse_problem_spec(section)).evaluator.evaluate(ring)
        assert evaluation.valid, evaluation.reason
        return evaluation

    corners = evaluate()
    lifted = corners.geometry["lifted"]
    assert len(corners.info["supports"]) == 4
    # pins at the nodes nearest the rectangle's corners are the corners' supports
    at_points = evaluate(
        supports="points", support_points=[[-6.0, -4.0], [6.0, -4.0], [6.0, 4.0], [-6.0, 4.0]]
    )
    assert at_points.info["supports"] == sorted(corners.info["supports"])
    assert at_points.metrics["E_M"] == pytest.approx(corners.metrics["E_M"], rel=1e-12)
    outer = evaluate(supports="boundary")
    loops = evaluate(supports="loops")
    n_outer, n_hole = sorted(len(loop) for loop in lifted.boundary_loops)[::-1]
    assert len(outer.info["supports"]) == n_outer
    assert len(loops.info["supports"]) == n_outer + n_hole
    # more supports, a stiffer frame: less strain energy under the same loads
    assert loops.metrics["E_M"] < outer.metrics["E_M"] < corners.metrics["E_M"]
