"""The command line of problems defined by data: union, problem, export (and run on a spec)."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest

from grammar_evo.cli import main
from grammar_evo.mesh.io import read_compas_json, write_compas_json, write_obj
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import grid
from grammar_evo.search.store import read_table


def centred(nx: int, ny: int, size=(10.0, 10.0)):
    g = grid(nx, ny, size=size)
    return g.with_vertices(g.vertices - [size[0] / 2, size[1] / 2, 0.0])


@pytest.mark.slow
def test_union_writes_supermeshes_with_provenance(tmp_path, capsys):
    write_compas_json(centred(3, 1), tmp_path / "a.json")
    write_obj(centred(2, 2), tmp_path / "b.obj")
    out = tmp_path / "u"
    assert main(["union", str(tmp_path / "a.json"), str(tmp_path / "b.obj"), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "1 supermeshes" in text
    listing = json.loads((out / "union.json").read_text())
    (sm,) = listing["supermeshes"]
    # 3 x 1 and 2 x 2 grids: their union is the 3 x 2 grid; of its 5 strips, the submesh
    # (a 2 x 1 grid) has 3, one column comes from the first input and one row from the second
    assert is_isomorphic(read_compas_json(out / sm["file"]), grid(3, 2))
    assert sorted(sm["provenance"], key=str) == [0, 1, "common", "common", "common"]
    # each input is the common strips and its own
    own = {i: [s for s, p in enumerate(sm["provenance"]) if p in ("common", i)] for i in (0, 1)}
    assert sm["strips_per_input"] == {"0": own[0], "1": own[1]}


def test_union_of_isomorphic_inputs_says_so(tmp_path, capsys):
    write_compas_json(centred(2, 2), tmp_path / "a.json")
    write_compas_json(centred(2, 2), tmp_path / "b.json")
    assert main(["union", str(tmp_path / "a.json"), str(tmp_path / "b.json")]) == 0
    assert "inputs 0 and 1 are isomorphic" in capsys.readouterr().out


def test_union_of_a_missing_file_is_an_error(tmp_path, capsys):
    assert main(["union", str(tmp_path / "none.json"), str(tmp_path / "b.json")]) == 2
    assert "none.json" in capsys.readouterr().err


CONFIG = """
    name = "square"
    output = "out"
    [problem]
    name = "square"
    supermesh = "grid.json"
    evaluator = "pillow"
    target_faces = 16
    [problem.symmetry]
    mirrors = ["x", "y"]
    [problem.boundary]
    kind = "rectangle"
    size = [10.0, 10.0]
    [problem.structure]
    second_order = false
    [algorithm]
    pop_size = 4
    [termination]
    generations = 2
    [executor]
    kind = "serial"
"""


@pytest.fixture
def config(tmp_path):
    write_compas_json(centred(3, 3), tmp_path / "grid.json")
    path = tmp_path / "square.toml"
    path.write_text(textwrap.dedent(CONFIG))
    return path


def test_problem_describes_the_space(config, tmp_path, capsys):
    drawing = tmp_path / "d.svg"
    assert main(["problem", str(config), "--drawing", str(drawing)]) == 0
    text = capsys.readouterr().out
    # a 3 x 3 grid has 6 strips; the mirrors pair the outer columns and the outer rows
    assert "genes: 4 strip groups, 16 genomes" in text
    assert "every genome decoded" in text and "small enough to enumerate outright" in text
    svg = drawing.read_text()
    assert svg.startswith("<svg") and svg.count("<polyline") == 6 and svg.count("<polygon") == 9


@pytest.mark.slow
def test_run_then_export_loads_in_compas(config, tmp_path, capsys):
    compas = pytest.importorskip("compas.datastructures")
    assert main(["run", str(config), "--quiet"]) == 0
    run_dir = tmp_path / "out"
    designs = read_table(run_dir, "designs")
    row = designs[designs.valid].iloc[0]
    out = tmp_path / "export"
    assert main(["export", str(run_dir), row.design, "-o", str(out)]) == 0
    coarse = compas.Mesh.from_json(out / f"{row.design}_coarse.json")
    dense = compas.Mesh.from_json(out / f"{row.design}_dense.json")
    assert coarse.attributes["metrics"]["E_M"] == pytest.approx(row.E_M, rel=1e-9)
    assert coarse.attributes["genome"] == row.genome
    # final 3D geometry: lifted onto the pillow (2 m high), corners on the ground
    z = np.array([dense.vertex_coordinates(v)[2] for v in dense.vertices()])
    assert z.min() == pytest.approx(0.0, abs=1e-9) and 0.5 < z.max() <= 2.0 + 1e-9
    assert dense.number_of_faces() > coarse.number_of_faces()
    assert main(["export", str(run_dir), row.genome, "--format", "obj", "-o", str(out)]) == 0
    obj = compas.Mesh.from_obj(out / f"{row.design}_dense.obj")
    assert obj.number_of_vertices() == dense.number_of_vertices()
    text = (out / f"{row.design}_coarse.obj").read_text()
    assert f"# metric E_M = {float(row.E_M)!r}" in text


@pytest.mark.slow
def test_export_of_an_unknown_design_is_an_error(config, tmp_path, capsys):
    assert main(["run", str(config), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["export", str(tmp_path / "out"), "nonesuch"]) == 2
    assert "no design 'nonesuch'" in capsys.readouterr().err


@pytest.mark.slow
def test_export_refuses_when_the_evaluation_no_longer_matches_the_store(config, tmp_path, capsys):
    import sqlite3

    assert main(["run", str(config), "--quiet"]) == 0
    run_dir = tmp_path / "out"
    row = read_table(run_dir, "designs").iloc[0]
    with sqlite3.connect(run_dir / "results.sqlite") as con:
        con.execute("UPDATE designs SET E_M = E_M * 2 WHERE design = ?", (row.design,))
    capsys.readouterr()
    assert main(["export", str(run_dir), row.design]) == 2
    assert "E_M evaluates to" in capsys.readouterr().err
    # the mesh file the run was built from changed: refused, naming it
    (tmp_path / "grid.json").write_text((tmp_path / "grid.json").read_text() + " ")
    assert main(["export", str(run_dir), row.design]) == 2
    assert "grid.json changed since the run" in capsys.readouterr().err


def test_union_without_a_common_submesh_says_why(tmp_path, capsys):
    from grammar_evo.mesh.primitives import pole_disc

    # deleting either strip of a single quad empties it, and no clean deletion of a
    # three-face pole disc is a single quad: the two share no submesh
    write_compas_json(grid(1, 1), tmp_path / "quad.json")
    write_compas_json(pole_disc(3), tmp_path / "disc.json")
    out = tmp_path / "u"
    assert (
        main(["union", str(tmp_path / "quad.json"), str(tmp_path / "disc.json"), "-o", str(out)])
        == 0
    )
    assert "the inputs have no common submesh" in capsys.readouterr().out
    listing = json.loads((out / "union.json").read_text())
    assert listing["supermeshes"] == [] and listing["why_none"]
