"""The shipped problem configs: the paper's two problems as data (the same problems as their
registered names), the courtyard example, and the British Museum meshes through a config."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from grammar_evo.config import load_config, parse_config
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import decode
from grammar_evo.errors import ConfigError
from grammar_evo.evaluators.reasons import reason_class
from grammar_evo.geometry.holes import inner_loops
from grammar_evo.mesh.io import read_compas_json
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic
from grammar_evo.search.store import read_table
from grammar_evo.spec import problem_of

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "runs"
SHARED = ROOT.parent / "shared" / "data" / "compas_examples"
BM = SHARED / "coarse_quad_mesh_british_museum.json"
BM_POLES = SHARED / "coarse_quad_mesh_british_museum_poles.json"
needs_shared = pytest.mark.skipif(not BM.is_file(), reason=f"shared data absent: {BM}")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["gridshell", "pillow"])
def test_paper_problem_as_data_is_the_registered_problem(name):
    spec = problem_of(load_config(RUNS / f"{name}_spec.toml").problem)
    registered = get_problem(name)
    a, b = spec.space.supermesh, registered.space.supermesh
    assert canonical_key(a) == canonical_key(b)
    # the pillow's supermesh is computed by the union of the saved designs and redrawn: the
    # same positions as the saved supermesh, to rounding
    assert np.allclose(a.vertices, b.vertices, atol=1e-9)
    assert spec.space.groups == registered.space.groups
    assert spec.objectives == registered.objectives
    assert spec.evaluator.config == registered.evaluator.config


@pytest.mark.slow
def test_pillow_as_data_records_its_union():
    info = problem_of(load_config(RUNS / "pillow_spec.toml").problem).info
    assert info["supermeshes"] == 1 and info["choice"] == "first"
    # 5 common strips (the ring and the grid's), 8 from design B, 4 from design A
    provenance = info["provenance"]
    assert (provenance.count(None), provenance.count(1), provenance.count(0)) == (5, 8, 4)


def test_courtyard_inputs_are_made_by_the_rules():
    from problems.courtyard import courtyard_inputs

    for made, name in zip(courtyard_inputs(), ("a", "b"), strict=True):
        saved = read_compas_json(ROOT / "problems" / "data" / f"courtyard_design_{name}.json")
        assert is_isomorphic(made, saved) and np.allclose(made.vertices, saved.vertices)
        assert made.n_boundaries == 2


@pytest.fixture(scope="module")
def courtyard():
    # the union of the two designs takes half a minute: built once
    return problem_of(load_config(RUNS / "courtyard.toml").problem)


@pytest.mark.slow
def test_courtyard_problem_has_a_hole_and_keeps_it(courtyard):
    problem = courtyard
    mesh = problem.space.supermesh
    assert mesh.n_boundaries == 2
    # the opening lies on its 4 m x 3 m rectangle after the redraw
    holes = [b for b in mesh.boundaries if np.abs(mesh.vertices[list(b), 0]).max() < 2.5]
    assert len(holes) == 1
    xy = mesh.vertices[list(holes[0]), :2]
    on_side = np.isclose(np.abs(xy[:, 0]), 2.0) | np.isclose(np.abs(xy[:, 1]), 1.5)
    assert on_side.all()
    assert set(problem.info["provenance"]) == {None, 0, 1}
    # deleting every strip with a rung on the opening collapses its edges: the opening is
    # gone, and as the paper says a design whose number of boundaries changes is invalid
    hole = set(holes[0])
    ending = {s for s, strip in enumerate(mesh.strips) if any(set(r) <= hole for r in strip.rungs)}
    genome = tuple(not set(g) & ending for g in problem.space.groups)
    assert decode(problem.space, genome).reason == "the number of boundaries changes"
    # one of them alone keeps the opening (and the design is valid)
    one = tuple(not set(g) & {min(ending)} for g in problem.space.groups)
    assert decode(problem.space, one).valid


def inner_loop_xy(evaluation) -> np.ndarray:
    """Plan positions of the relaxed mesh's inner boundary (the one loop that is not outer)."""
    relaxed = evaluation.geometry["relaxed"]
    (loop,) = inner_loops(relaxed)
    return relaxed.vertices[loop, :2]


def on_rectangle(xy: np.ndarray, lo, hi, tol: float = 1e-9) -> bool:
    """Whether every point lies on the outline of the rectangle [lo, hi] (by hand)."""
    inside = np.all((xy >= np.array(lo) - tol) & (xy <= np.array(hi) + tol))
    on_side = np.isclose(xy, lo, atol=tol) | np.isclose(xy, hi, atol=tol)
    return bool(inside and on_side.any(axis=1).all())


@pytest.mark.slow
def test_courtyard_designs_get_metrics_with_the_opening_on_its_outline(courtyard):
    problem = courtyard
    space, evaluator = problem.space, problem.evaluator
    mesh = space.supermesh
    hole = next(set(b) for b in mesh.boundaries if np.abs(mesh.vertices[list(b), 0]).max() < 2.5)
    ending = sorted(
        s for s, strip in enumerate(mesh.strips) if any(set(r) <= hole for r in strip.rungs)
    )
    # the whole supermesh, and two designs that each delete one strip ending on the opening
    # (its ten coarse vertices less one merged: still one on each of its four corners)
    for cleared in ((), (ending[0],), (ending[-1],)):
        genome = tuple(not set(g) & set(cleared) for g in space.groups)
        evaluation = evaluator.evaluate(decode(space, genome).mesh)
        assert evaluation.valid, (cleared, evaluation.reason)
        assert all(np.isfinite(evaluation.metrics[m]) for m in problem.objectives)
        assert evaluation.metrics["LP"] > 0
        # the opening slid on its own 4 m x 3 m outline, a vertex on each corner
        xy = inner_loop_xy(evaluation)
        assert on_rectangle(xy, (-2.0, -1.5), (2.0, 1.5))
        for corner in ((-2.0, -1.5), (2.0, -1.5), (2.0, 1.5), (-2.0, 1.5)):
            assert np.isclose(xy, corner, atol=1e-12).all(axis=1).any()


@pytest.mark.slow
@needs_shared
def test_british_museum_meshes_through_a_config(tmp_path):
    """The real meshes end to end: read (one of them clockwise), its design space searched
    with the gridshell on its own outline and courtyard, the courtyard sliding on the input's
    inner outline (the square [4, 6]²); designs stored with their metrics or their reason,
    none lost."""
    from grammar_evo.search.runner import run_search

    data = {
        "name": "bm",
        "output": str(tmp_path / "out"),
        "problem": {
            "name": "british_museum",
            "inputs": [str(BM_POLES)],
            "evaluator": "gridshell",
            "target_faces": 60,
            "reject_concave": False,
            "boundary": {"kind": "mesh"},
        },
        "algorithm": {"pop_size": 4},
        "termination": {"generations": 2},
        "executor": {"kind": "serial"},
    }
    config = parse_config(data)
    problem = problem_of(config.problem)
    space, evaluator = problem.space, problem.evaluator
    mesh = space.supermesh
    assert mesh.n_boundaries == 2
    assert space.n_genes == read_compas_json(BM_POLES).n_strips
    # the input design itself gets its metrics, its courtyard on the input's own square
    evaluation = evaluator.evaluate(decode(space, (True,) * space.n_genes).mesh)
    assert evaluation.valid, evaluation.reason
    assert all(np.isfinite(v) for v in evaluation.metrics.values())
    assert evaluation.metrics["LP"] > 0
    xy = inner_loop_xy(evaluation)
    assert on_rectangle(xy, (4.0, 4.0), (6.0, 6.0))
    for corner in ((4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)):
        assert np.isclose(xy, corner, atol=1e-12).all(axis=1).any()
    # deleting other strips leaves designs whose courtyard corners have two faces each: the
    # smoothing folds them, so they are untangled, and get their metrics with the courtyard
    # still on its square
    for bits in ("1111110011110", "1111100111111"):
        evaluation = evaluator.evaluate(decode(space, tuple(b == "1" for b in bits)).mesh)
        assert evaluation.valid, (bits, evaluation.reason)
        assert evaluation.info["relax_untangled"] > 0
        assert all(np.isfinite(v) for v in evaluation.metrics.values())
        assert on_rectangle(inner_loop_xy(evaluation), (4.0, 4.0), (6.0, 6.0))
    # the courtyard's four sides are rungs of four strips: deleting one merges two of its
    # corners (three coarse vertices for four corners: a face would wrap one), two delete it
    hole = next(set(b) for b in mesh.boundaries if len(b) == 4)
    ending = [s for s, strip in enumerate(mesh.strips) if any(set(r) <= hole for r in strip.rungs)]
    assert len(ending) == 4
    for s in ending:
        design = decode(space, tuple(not set(g) & {s} for g in space.groups))
        assert design.valid and reason_class(evaluator.evaluate(design.mesh).reason) == (
            "place-corners"
        )
    # two of them collapse the courtyard (here into a non-manifold mesh): never a design
    pairs = [
        decode(space, tuple(not set(g) & {a, b} for g in space.groups)).reason
        for i, a in enumerate(ending)
        for b in ending[i + 1 :]
    ]
    assert len(pairs) == 6 and all(pairs)
    result = run_search(config)
    assert result.status == "completed"
    designs = read_table(result.run_dir, "designs")
    assert len(designs) == result.unique_designs > 0
    assert designs.loc[~designs.valid, "reason"].str.len().gt(0).all()


@needs_shared
def test_british_museum_union_says_why_there_is_none():
    data = {
        "problem": {
            "name": "bm",
            "inputs": [str(BM), str(BM_POLES)],
            "evaluator": "gridshell",
            "boundary": {"kind": "mesh"},
        },
        "termination": {"generations": 1},
    }
    with pytest.raises(
        ConfigError,
        match=r"\[problem\] inputs have no union supermesh: "
        r"submesh 0: strip \d+ of input 1 cannot be added",
    ):
        problem_of(parse_config(data).problem)


def test_registered_shorthand_and_data_share_the_builder():
    # a registered name still builds through the registry; a spec never reaches it
    config = parse_config({"problem": {"name": "toy"}, "termination": {"generations": 1}})
    assert config.problem.spec is None
    assert problem_of(config.problem).space.n_genes == get_problem("toy").space.n_genes
    assert dataclasses.asdict(config.problem)["spec"] is None
