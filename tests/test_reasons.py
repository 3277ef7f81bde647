"""Reason classes (#16.6): every design rejected for one cause gets one stable class, whatever
face or vertex its reason names; the report counts invalid genomes by class."""

import pytest

from analysis.run_report import invalid_by_class
from grammar_evo.evaluators import PillowEvaluator, pillow_config
from grammar_evo.evaluators.reasons import REASON_CLASSES, reason_class
from grammar_evo.evaluators.result import Evaluation
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.search.records import Record

# reasons as the evaluators word them (stage prefix added by Evaluator.evaluate)
CASES = [
    (
        "relax: relaxation left 3 concave faces (first: dense face 7 of coarse face 2)",
        "relax-concave",
    ),
    (
        "relax: relaxation left 41 concave faces (first: dense face 113 of coarse face 9)",
        "relax-concave",
    ),
    ("relax: relaxation folded 2 faces (first: dense face 5 of coarse face 1)", "relax-folded"),
    ("relax: relaxation did not reach its tolerance in 100 iterations", "relax-budget"),
    (
        "relax: two curve corners have the same closest coarse boundary vertex 3: the boundary "
        "has too few coarse vertices near the corners",
        "place-corners",
    ),
    (
        "relax: the outer boundary has 3 coarse vertices for the 4 corners of the boundary "
        "curve: fewer vertices than supports",
        "place-corners",
    ),
    (
        "relax: coarse boundary vertices 4 and 9 land on the same point of the boundary curve",
        "place-coincident",
    ),
    (
        "fdm: force density equations are singular: free vertex 12 is in a connected part of 3 "
        "joined to no fixed vertex",
        "fdm-singular",
    ),
    (
        "frame: mechanism: stiffness matrix is singular: the part of the frame with node 4 (2 "
        "nodes) has no support",
        "frame-mechanism",
    ),
    (
        "frame: second-order analysis under the point load did not converge in 50 iterations",
        "frame-second-order",
    ),
    ("metrics: E_P is not finite (nan)", "metric-nonfinite"),
    ("invalid mesh: empty mesh: every face was deleted", "mesh-invalid"),
    ("the Euler characteristic changes", "mesh-euler"),
    ("the number of boundaries changes", "mesh-boundaries"),
    ("evaluator raised ZeroDivisionError: division by zero (x.py:3)", "evaluator-error"),
]


@pytest.mark.parametrize("reason, code", CASES)
def test_reasons_map_to_their_class_whatever_their_details(reason, code):
    assert reason_class(reason) == code
    assert code in REASON_CLASSES


def test_unknown_reasons_get_a_class_of_their_stage_not_another_cause():
    assert reason_class("planarise: a new failure") == "planarise-other"
    assert reason_class("no stage at all") == "input-other"
    assert reason_class(None) is None


def test_an_evaluation_and_a_record_carry_the_class_of_their_reason():
    # one pseudo-quad: three boundary vertices cannot carry the square's four supports
    mesh = QuadMesh([(0.0, -1.0), (1.2, 0.0), (0.0, 1.0)], [(0, 1, 2, 2)])
    evaluator = PillowEvaluator(
        pillow_config(span=10.0, centre=(0.0, 0.0), target_faces=16, second_order=False)
    )
    evaluation = evaluator.evaluate(mesh)
    assert not evaluation.valid
    assert evaluation.reason_class == "place-corners"
    record = Record(b"k", (True,), False, evaluation.reason, {})
    assert record.reason_class == "place-corners"
    assert Evaluation({}, True).reason_class is None


def test_the_report_counts_invalid_genomes_by_class():
    invalid = {
        CASES[0][0]: 5,
        CASES[1][0]: 2,
        CASES[2][0]: 1,
        "the Euler characteristic changes": 6,
    }
    table = invalid_by_class(invalid)
    assert table[["class", "genomes"]].values.tolist() == [
        ["relax-concave", 7],
        ["mesh-euler", 6],
        ["relax-folded", 1],
    ]
    assert all(table["meaning"].str.len() > 0)
