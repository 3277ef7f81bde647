"""``[problem.structure]`` point loads and support points: bad input named by key and index
before the run, the evaluator configured from them, and the registered problems as spec
tables through the same builder."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from grammar_evo.config import load_config, parse_config
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.io import write_compas_json
from grammar_evo.mesh.primitives import grid
from grammar_evo.spec import build_problem, parse_problem_spec, problem_of

RUNS = Path(__file__).resolve().parents[1] / "runs"
W = "[problem.structure]"


@pytest.fixture
def folder(tmp_path):
    """A 3 x 2 grid over [-3, 3] x [-2, 2] (m)."""
    g = grid(3, 2, size=(6.0, 4.0))
    write_compas_json(g.with_vertices(g.vertices - [3.0, 2.0, 0.0]), tmp_path / "grid.json")
    return tmp_path


def section(evaluator: str = "gridshell", **structure) -> dict:
    return {
        "name": "mine",
        "supermesh": "grid.json",
        "evaluator": evaluator,
        "target_faces": 24,
        "boundary": {"kind": "mesh"},
        "structure": structure,
    }


def parse_error(folder: Path, evaluator: str = "gridshell", **structure) -> str:
    with pytest.raises(ConfigError) as info:
        parse_problem_spec(section(evaluator, **structure), folder)
    return str(info.value)


def build_error(folder: Path, evaluator: str = "gridshell", **structure) -> str:
    spec = parse_problem_spec(section(evaluator, **structure), folder)
    with pytest.raises(ConfigError) as info:
        build_problem(spec)
    return str(info.value)


@pytest.mark.parametrize("evaluator", ["gridshell", "pillow"])
@pytest.mark.parametrize(
    "structure, expected",
    [
        ({"point_loads": 5.0}, f"{W} point_loads must be list"),
        ({"point_loads": [0.0, 0.0, 1.0]}, f"{W} point_loads[0] must be a list [x, y, kN]"),
        (
            {"point_loads": [[0.0, 0.0, 1.0], [1.0, 1.0]]},
            f"{W} point_loads[1] must be a list [x, y, kN]",
        ),
        (
            {"point_loads": [[0.0, 0.0, 1.0], [1.0, 1.0, math.nan]]},
            f"{W} point_loads[1]: the force must be a finite number",
        ),
        (
            {"point_loads": [[0.0, 0.0, math.inf]]},
            f"{W} point_loads[0]: the force must be a finite number",
        ),
        (
            {"point_loads": [[0.0, 0.0, "ten"]]},
            f"{W} point_loads[0]: the force must be a finite number",
        ),
        (
            {"point_loads": [[math.nan, 0.0, 1.0]]},
            f"{W} point_loads[0] (its point [x, y]) must be a list of 2 finite numbers",
        ),
        (
            {"support_points": [[0.0, 0.0], [1.0]]},
            f"{W} support_points[1] must be a list of 2 finite numbers",
        ),
        (
            {"support_points": [[0.0, 0.0]], "support_tolerance": -1.0},
            f"{W} support_tolerance must be a positive, finite number",
        ),
        ({"support_tolerance": 0.2}, f"{W} support_tolerance applies only with support_points"),
    ],
)
def test_malformed_point_loads_and_support_points_name_key_and_index(
    folder, evaluator, structure, expected
):
    assert expected in parse_error(folder, evaluator, **structure)


def test_a_config_refuses_a_force_that_is_not_finite_before_the_schema(folder):
    # the config's own check of every number in [problem] comes first, naming the entry
    data = {
        "problem": section(point_loads=[[0.0, 0.0, 1.0], [1.0, 1.0, math.nan]]),
        "termination": {"generations": 1},
    }
    with pytest.raises(ConfigError, match=r"structure\.point_loads\[1\]\[2\] must be a finite"):
        parse_config(data, base=folder)


def test_supports_points_needs_points(folder):
    assert "supports = 'points' needs support_points" in parse_error(
        folder, "pillow", supports="points"
    )


def test_gridshell_supports_only_the_boundary_and_columns(folder):
    message = parse_error(folder, supports="corners")
    assert "supports must be 'boundary' for the gridshell" in message
    assert "support_points add columns" in message


def test_the_pillow_needs_a_point_load(folder):
    message = parse_error(folder, "pillow", point_loads=[])
    assert f"{W} point_loads: the pillow's point-load case (E_P) needs at least one" in message


@pytest.mark.parametrize("evaluator", ["gridshell", "pillow"])
def test_a_point_load_off_the_plan_names_its_index(folder, evaluator):
    # the plan is [-3, 3] x [-2, 2]: (5, 0) lies 2 m beyond its right side
    message = build_error(folder, evaluator, point_loads=[[0.0, 0.0, 1.0], [5.0, 0.0, 1.0]])
    assert f"{W} point_loads[1]: the point (5, 0) is not on the roof: it lies 2 beyond" in message


@pytest.mark.parametrize("evaluator", ["gridshell", "pillow"])
def test_a_support_point_off_the_plan_by_more_than_the_tolerance(folder, evaluator):
    # (0, 2.3) lies 0.3 m above the top side: within 0.5 m it is accepted, not within 0.2 m
    build_problem(parse_problem_spec(section(evaluator, support_points=[[0.0, 2.3]]), folder))
    message = build_error(
        folder, evaluator, support_points=[[0.0, 0.0], [0.0, 2.3]], support_tolerance=0.2
    )
    assert (
        f"{W} support_points[1]: the point (0, 2.3) lies 0.3 off the plan, more than "
        "support_tolerance = 0.2"
    ) in message


def test_points_on_the_plan_configure_the_evaluators(folder):
    gridshell = build_problem(
        parse_problem_spec(
            section(point_loads=[[1.0, 0.5, 20.0]], support_points=[[0.0, 0.0]]), folder
        )
    )
    cfg = gridshell.evaluator.config
    assert cfg.point_loads == ((1.0, 0.5, 20.0),)  # kN, as the area load
    assert cfg.support_points == ((0.0, 0.0),) and cfg.support_tolerance == 0.5
    pillow = build_problem(
        parse_problem_spec(
            section(
                "pillow",
                point_loads=[[1.0, 0.5, 20.0], [-1.0, 0.5, 20.0]],
                support_points=[[0.0, 0.0]],
                support_tolerance=0.3,
            ),
            folder,
        )
    )
    cfg = pillow.evaluator.config
    assert cfg.point_loads == ((1.0, 0.5, 20e3), (-1.0, 0.5, 20e3))  # N
    assert cfg.supports == "corners" and cfg.support_points == ((0.0, 0.0),)
    assert cfg.support_tolerance == 0.3
    # the default: 100 kN at the centre of the plan's box
    default = build_problem(parse_problem_spec(section("pillow"), folder)).evaluator.config
    assert default.point_loads == ((0.0, 0.0, 100e3),)


def test_gridshell_shorthand_is_the_shipped_spec():
    from problems.catalog import DATA, gridshell_table

    shipped = load_config(RUNS / "gridshell_spec.toml").problem.spec
    assert parse_problem_spec(gridshell_table(), DATA) == shipped


def test_pillow_shorthand_is_the_shipped_spec_on_the_saved_supermesh():
    from problems.catalog import DATA, pillow_table

    shipped = load_config(RUNS / "pillow_spec.toml").problem.spec
    shorthand = parse_problem_spec(pillow_table(), DATA)
    # the shipped config unites the two designs and redraws the union; the shorthand reads
    # the saved supermesh (that union, redrawn: tests/test_spec_problems.py)
    assert shorthand.supermesh.path == str(DATA / "pillow_supermesh.json")
    assert (shipped.redraw, shorthand.redraw) == (True, False)
    same = ("inputs", "supermesh", "choose", "redraw")
    for field in shorthand.__dataclass_fields__:
        if field not in same:
            assert getattr(shorthand, field) == getattr(shipped, field), field


def test_registered_problems_are_built_by_the_spec_builder():
    config = parse_config({"problem": {"name": "gridshell"}, "termination": {"generations": 1}})
    assert config.problem.spec is None  # a shorthand: the stored config stays the name
    problem = problem_of(config.problem)
    # what build_problem records: the supermesh file read and the groups it made
    assert problem.info["supermesh"].endswith("gridshell_supermesh.json")
    assert problem.info["evaluator"] == "gridshell" and problem.info["boundary"] == "ellipse"
    assert problem.info["construction"] == "two_rings_half_columns"
    assert [list(g) for g in problem.space.groups] == problem.info["groups"]
    from problems.catalog import build_gridshell

    with pytest.raises(ConfigError, match=r"\[problem\] target_faces must be an integer >= 1"):
        build_gridshell(target_faces=0)
    assert np.isfinite(problem.evaluator.config.load)


def test_a_point_load_just_inside_an_ellipse_is_on_the_plan():
    from grammar_evo.geometry.curves import Ellipse
    from problems.catalog import DATA, gridshell_table

    def structure(x: float, y: float) -> dict:
        table = gridshell_table(target_faces=60)
        table["structure"]["point_loads"] = [[x, y, 5.0]]
        return table

    # 1 µm inside the 15 m x 10 m ellipse, half-way between two of 720 points evenly spaced
    # on it (a polygon through them passes 0.1 mm inside there): on the plan
    ellipse = Ellipse(7.5, 5.0)
    x, y = (1 - 1.5e-7) * ellipse.point(np.array([0.5 * ellipse.length / 720]))[0]
    inner = build_problem(parse_problem_spec(structure(x, y), DATA))
    assert inner.evaluator.config.point_loads == ((x, y, 5.0),)
    with pytest.raises(ConfigError, match=r"point_loads\[0\]: the point \(7.501, 0\) is not on"):
        build_problem(parse_problem_spec(structure(7.501, 0.0), DATA))
