"""Problems defined by data: the [problem] schema, its errors, the builder, plug-in evaluators."""

from __future__ import annotations

import math
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from grammar_evo.config import load_config, parse_config
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.io import write_compas_json, write_obj
from grammar_evo.mesh.primitives import grid
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.spec import build_problem, parse_problem_spec, problem_of, spec_from_dict
from grammar_evo.spec.meshes import counter_clockwise, plan_area

PLUGIN = """
import math

def counts(mesh, scale=1.0):
    return {"faces": scale * mesh.n_faces, "strips": float(mesh.n_strips)}

def odd_nan(mesh):
    return {"faces": float(mesh.n_faces), "strips": math.nan if mesh.n_faces == 2 else 1.0}

def boom(mesh):
    raise RuntimeError("kaput")

def text(mesh):
    return "not metrics"

class Counter:
    def __init__(self, offset=0.0):
        self.offset = offset

    def evaluate(self, mesh):
        return {"faces": mesh.n_faces + self.offset}
"""


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A folder with a 3 x 2 grid (6 x 4 m about the origin), a plug-in module on the path."""
    g = grid(3, 2, size=(6.0, 4.0))
    g = g.with_vertices(g.vertices - [3.0, 2.0, 0.0])
    write_compas_json(g, tmp_path / "grid.json")
    write_obj(g, tmp_path / "grid.obj")
    (tmp_path / "spec_plugin_mod.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("spec_plugin_mod", None)
    return tmp_path


def problem(folder: Path, **keys) -> dict:
    section = {"name": "mine", "supermesh": "grid.json", "evaluator": "gridshell", **keys}
    return {"problem": section, "termination": {"generations": 1}}


def error(data: dict, folder: Path) -> str:
    with pytest.raises(ConfigError) as info:
        parse_config(data, base=folder)
    return str(info.value)


@pytest.mark.parametrize(
    "keys, expected",
    [
        ({"supermesh": "missing.json"}, "[problem] supermesh: no such file"),
        ({"supermesh": "grid.txt"}, "not a mesh file"),
        ({"inputs": ["grid.json"]}, "exactly one of inputs"),
        ({"evaluator": "frame"}, "[problem] evaluator must be one of"),
        ({"target_faces": 0}, "[problem] target_faces must be an integer >= 1"),
        ({"objectives": ["LP", "LP"]}, "[problem] objectives must be distinct"),
        ({"colour": 1}, "[problem]: unknown key 'colour'"),
        ({"boundary": {"kind": "ellipse"}}, "[problem.boundary] semi_axes is missing"),
        ({"boundary": {"kind": "ellipse", "semi_axes": [1.0, -1.0]}}, "semi_axes must be positive"),
        ({"boundary": {"kind": "circle", "radius": 2.0, "size": [1, 1]}}, "unknown key 'size'"),
        ({"surface": {"kind": "pillow"}}, "[problem.surface] kind must be one of fdm"),
        ({"surface": {"rise": 2.0, "force_density": 1.0}}, "either rise"),
        ({"structure": {"supports": "corners"}}, "supports must be 'boundary' for the gridshell"),
        ({"structure": {"sections": {"interior": [100.0, 60.0]}}}, "applies only to the pillow"),
        (
            {"evaluator": "pillow", "structure": {"sections": {"interior": [100.0, 60.0]}}},
            "[problem.structure] sections.interior needs D > 0 and 0 < t <= D/2",
        ),
        ({"evaluator": "pillow", "structure": {"material": "wood"}}, "material must be one of"),
        ({"structure": {"area_load": math.nan}}, "must be a finite number"),
        ({"symmetry": {"mirrors": [[0, 0]]}}, "[problem.symmetry] mirrors[0] must be a non-zero"),
        ({"symmetry": {"rotations": [1]}}, "rotations must be orders"),
        ({"groups": [[0], []]}, "[problem] groups must be a non-empty list"),
        ({"groups": [[0]], "symmetry": {"mirrors": ["x"]}}, "either groups or [problem.symmetry]"),
        ({"evaluator_params": {"a": 1}}, "evaluator_params applies only to a plug-in"),
        ({"choose": "first"}, "choose applies only with inputs"),
    ],
)
def test_bad_keys_name_the_key(folder, keys, expected):
    assert expected in error(problem(folder, **keys), folder)


def test_params_do_not_go_with_a_spec(folder):
    data = problem(folder)
    data["problem"]["params"] = {}
    assert "params applies only to a registered problem" in error(data, folder)


def test_paths_are_read_from_the_config_file(folder):
    (folder / "runs").mkdir()
    path = folder / "runs" / "mine.toml"
    path.write_text(
        textwrap.dedent("""
        [problem]
        name = "mine"
        inputs = ["../grid.json", "../grid.obj"]
        evaluator = "gridshell"
        [termination]
        generations = 1
    """)
    )
    spec = load_config(path).problem.spec
    assert [Path(f.path) for f in spec.inputs] == [folder / "grid.json", folder / "grid.obj"]
    assert spec.inputs[0].sha256 != spec.inputs[1].sha256  # the bytes of each file


def test_a_file_that_is_not_a_quad_mesh_is_named(folder):
    (folder / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    config = parse_config(problem(folder, supermesh="tri.obj"), base=folder)
    with pytest.raises(ConfigError, match=r"\[problem\] supermesh: .*tri.obj"):
        problem_of(config.problem)


def test_stored_spec_round_trips(folder):
    from dataclasses import asdict

    spec = parse_problem_spec(
        {
            **problem(
                folder, symmetry={"mirrors": ["x", [1.0, 1.0]]}, structure={"area_load": 2.0}
            )["problem"]
        },
        base=folder,
    )
    # what a store keeps: JSON of asdict (tuples become lists)
    import json

    assert spec_from_dict(json.loads(json.dumps(asdict(spec)))) == spec


def test_clockwise_meshes_are_turned_counter_clockwise():
    g = grid(2, 1, size=(2.0, 1.0))
    flipped = QuadMesh(g.vertices, [(a, d, c, b) for a, b, c, d in g.faces])
    assert plan_area(flipped) == pytest.approx(-2.0)  # two unit cells, clockwise
    assert plan_area(counter_clockwise(flipped)) == pytest.approx(2.0)
    assert counter_clockwise(g) is g


def test_boundary_that_does_not_fit_the_plan(folder):
    # the grid spans 6 x 4 m; the ellipse of semi-axes 3, 2 misses its corners by the distance
    # from (3, 2) to the ellipse (brute force over a million points of it)
    t = np.linspace(0, 2 * np.pi, 1_000_001)
    gap = np.hypot(3 * np.cos(t) - 3, 2 * np.sin(t) - 2).min()
    data = problem(
        folder, boundary={"kind": "ellipse", "semi_axes": [3.0, 2.0], "fit_tolerance": 0.1}
    )
    with pytest.raises(
        ConfigError,
        match=r"\[problem.boundary\].*does not fit the stated "
        rf"plan.*lies {gap:.3g} off",
    ):
        problem_of(parse_config(data, base=folder).problem)
    data["problem"]["boundary"]["fit_tolerance"] = 1.0
    problem_of(parse_config(data, base=folder).problem)  # within a metre it fits


def test_rectangle_boundary_fits_and_configures_the_gridshell(folder):
    data = problem(
        folder,
        boundary={"kind": "rectangle", "size": [6.0, 4.0]},
        structure={"area_load": 0.5},
        surface={"force_density": 2.0},
        target_faces=24,
    )
    built = problem_of(parse_config(data, base=folder).problem)
    cfg = built.evaluator.config
    assert (cfg.load, cfg.force_density, cfg.rise, cfg.target_faces) == (0.5, 2.0, None, 24)
    assert np.allclose(cfg.boundary.points, [(-3, -2), (3, -2), (3, 2), (-3, 2)])


def test_symmetry_groups_and_a_symmetry_that_does_not_map(folder):
    # a 3 x 2 grid about the origin: the mirrors pair the strips whose centres (means of their
    # rung midpoints) are mirror images: the outer columns, and the two rows
    data = problem(folder, symmetry={"mirrors": ["x", "y"]})
    built = problem_of(parse_config(data, base=folder).problem)
    mesh = built.space.supermesh
    centre = [
        np.mean([(mesh.vertices[a, :2] + mesh.vertices[b, :2]) / 2 for a, b in s.rungs], axis=0)
        for s in mesh.strips
    ]
    orbit = [
        frozenset(
            t for t in range(mesh.n_strips) if np.allclose(np.abs(centre[t]), np.abs(centre[s]))
        )
        for s in range(mesh.n_strips)
    ]
    assert built.space.groups == tuple(sorted({tuple(sorted(o)) for o in orbit}))
    assert len(built.space.groups) == 3
    bad = problem(folder, symmetry={"rotations": [4]})
    with pytest.raises(ConfigError, match=r"\[problem.symmetry\]: the symmetry does not map"):
        problem_of(parse_config(bad, base=folder).problem)


def test_groups_must_partition_the_strips(folder):
    data = problem(folder, groups=[[0, 1], [2, 3]])  # strip 4 left out
    with pytest.raises(ConfigError, match=r"\[problem\] groups: .*each of the 5 strips"):
        problem_of(parse_config(data, base=folder).problem)


def test_objective_the_evaluator_does_not_compute(folder):
    data = problem(folder, objectives=["LP", "mass"])
    with pytest.raises(ConfigError, match=r"objectives: 'mass' is not a metric"):
        problem_of(parse_config(data, base=folder).problem)


def plugin(folder, name, **keys):
    data = problem(folder, evaluator=f"spec_plugin_mod:{name}", **keys)
    return problem_of(parse_config(data, base=folder).problem)


def test_plugin_function_with_params(folder):
    built = plugin(folder, "counts", evaluator_params={"scale": 2.0})
    assert built.objectives == ("faces", "strips")
    evaluation = built.evaluator.evaluate(grid(2, 1))
    assert evaluation.valid and dict(evaluation.metrics) == {"faces": 4.0, "strips": 3.0}


def test_plugin_class_is_built_with_params(folder):
    built = plugin(folder, "Counter", evaluator_params={"offset": 0.5})
    assert built.evaluator.evaluate(grid(2, 2)).metrics["faces"] == 4.5


def test_plugin_nan_on_some_designs_makes_them_invalid(folder):
    built = plugin(folder, "odd_nan")  # the 6-face supermesh is fine
    evaluation = built.evaluator.evaluate(grid(2, 1))
    assert not evaluation.valid and "metric 'strips' is not finite" in evaluation.reason
    assert math.isnan(evaluation.metrics["faces"])


@pytest.mark.parametrize(
    "name, expected",
    [
        ("boom", "fails on the supermesh: RuntimeError: kaput"),
        ("text", "not a mapping of metrics"),
        ("nothing", "has no 'nothing'"),
    ],
)
def test_plugin_failing_on_the_supermesh_is_refused_before_the_run(folder, name, expected):
    with pytest.raises(ConfigError, match=r"\[problem\] evaluator") as info:
        plugin(folder, name)
    assert expected in str(info.value)


def test_plugin_module_that_does_not_import(folder):
    with pytest.raises(ConfigError, match=r"cannot import 'no_such_module_here'"):
        problem_of(
            parse_config(problem(folder, evaluator="no_such_module_here:f"), base=folder).problem
        )


def test_plugin_by_entry_point_name_missing(folder):
    data = problem(folder, evaluator=":absent")
    with pytest.raises(ConfigError, match="no evaluator 'absent' is registered"):
        problem_of(parse_config(data, base=folder).problem)


def test_plugin_evaluator_pickles_without_its_function(folder):
    import pickle

    built = plugin(folder, "counts")
    copy = pickle.loads(pickle.dumps(built.evaluator))
    assert copy.evaluate(grid(1, 1)).metrics["faces"] == 1.0


def test_build_problem_from_inputs_records_the_choice(folder):
    a = grid(3, 1, size=(6.0, 4.0))
    b = grid(2, 2, size=(6.0, 4.0))
    write_compas_json(a.with_vertices(a.vertices - [3.0, 2.0, 0.0]), folder / "a.json")
    write_compas_json(b.with_vertices(b.vertices - [3.0, 2.0, 0.0]), folder / "b.json")
    section = {"name": "u", "inputs": ["a.json", "b.json"], "evaluator": "spec_plugin_mod:counts"}
    built = build_problem(parse_problem_spec(section, folder))
    # the union of a 3 x 1 and a 2 x 2 grid is the 3 x 2 grid (5 strips)
    assert built.space.supermesh.n_strips == 5
    assert built.info["supermeshes"] == 1 and built.info["supermesh_index"] == 0
    with pytest.raises(ConfigError, match="supermesh_index 3 is out of range: the union has 1"):
        build_problem(parse_problem_spec({**section, "supermesh_index": 3}, folder))


def test_union_is_kept_and_damaged_entries_are_ignored(folder, monkeypatch):
    from grammar_evo.spec.union_cache import entry_path

    monkeypatch.setenv("GRAMMAR_EVO_CACHE", str(folder / "cache"))
    for name, mesh in (
        ("a.json", grid(3, 1, size=(6.0, 4.0))),
        ("b.json", grid(2, 2, size=(6.0, 4.0))),
    ):
        write_compas_json(mesh, folder / name)
    spec = parse_problem_spec(
        {"name": "u", "inputs": ["a.json", "b.json"], "evaluator": "spec_plugin_mod:counts"}, folder
    )
    first = build_problem(spec)
    path = entry_path(spec)
    assert path.is_file()
    again = build_problem(spec)
    assert again.space.supermesh.faces == first.space.supermesh.faces
    assert np.array_equal(again.space.supermesh.vertices, first.space.supermesh.vertices)
    assert again.info == first.info
    path.write_text("{ damaged")
    assert build_problem(spec).space.supermesh.faces == first.space.supermesh.faces
    assert path.read_text().startswith('{"mesh"')  # replaced by a good entry
    # another choice is another entry
    other = parse_problem_spec(
        {
            "name": "u",
            "inputs": ["a.json", "b.json"],
            "choose": "first",
            "evaluator": "spec_plugin_mod:counts",
        },
        folder,
    )
    assert entry_path(other) != path
    monkeypatch.setenv("GRAMMAR_EVO_CACHE", "off")
    assert entry_path(spec) is None


def test_a_run_stores_how_its_problem_was_built(folder, monkeypatch):
    from grammar_evo.search.runner import run_search
    from grammar_evo.search.store import Store, store_path

    monkeypatch.setenv("GRAMMAR_EVO_CACHE", "off")
    for name, mesh in (("a.json", grid(3, 1)), ("b.json", grid(2, 2))):
        write_compas_json(mesh, folder / name)
    data = {
        "output": str(folder / "out"),
        "executor": {"kind": "serial"},
        "algorithm": {"pop_size": 4},
        "termination": {"generations": 2},
        "problem": {
            "name": "u",
            "inputs": ["a.json", "b.json"],
            "evaluator": "spec_plugin_mod:counts",
        },
    }
    result = run_search(parse_config(data, base=folder))
    with Store.open(store_path(result.run_dir), readonly=True) as store:
        stored = store.run_info()["config"]
    assert stored["problem_info"]["supermesh_index"] == 0
    assert stored["problem_info"]["supermeshes"] == 1
    assert [Path(f["path"]).name for f in stored["problem"]["spec"]["inputs"]] == [
        "a.json",
        "b.json",
    ]
    # resuming the same config finds the same problem
    again = run_search(parse_config(data, base=folder), resume=True)
    assert again.unique_designs >= result.unique_designs  # resumed, not refused


def test_rotation_symmetry_groups(tmp_path):
    # a 2 x 2 grid about the origin: the quarter turn maps each of its four strips (two
    # columns, two rows) onto the next, so all four are one gene
    g = grid(2, 2, size=(4.0, 4.0))
    write_compas_json(g.with_vertices(g.vertices - [2.0, 2.0, 0.0]), tmp_path / "g.json")
    section = {
        "name": "r",
        "supermesh": "g.json",
        "evaluator": "gridshell",
        "boundary": {"kind": "rectangle", "size": [4.0, 4.0]},
        "symmetry": {"rotations": [4]},
    }
    assert build_problem(parse_problem_spec(section, tmp_path)).space.groups == ((0, 1, 2, 3),)
    # a half turn only swaps the two columns and the two rows
    section["symmetry"] = {"rotations": [2]}
    assert len(build_problem(parse_problem_spec(section, tmp_path)).space.groups) == 2
