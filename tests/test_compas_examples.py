"""The shared COMPAS examples load with their true counts and every strip deletion works."""

import json

import pytest

from grammar_evo.errors import MeshError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.io import (
    mesh_from_compas_data,
    mesh_to_compas_data,
    read_compas_json,
    write_compas_json,
    write_obj,
)
from grammar_evo.mesh.isomorphism import is_isomorphic


def test_coarse_counts(examples_dir):
    m = read_compas_json(examples_dir / "coarse_quad_mesh_british_museum.json")
    assert (m.n_vertices, m.n_faces, m.n_boundaries) == (20, 12, 2)
    assert not m.poles and m.euler_characteristic == 0


def test_poles_counts(examples_dir):
    m = read_compas_json(examples_dir / "coarse_quad_mesh_british_museum_poles.json")
    assert m.n_faces == 16
    assert sum(f[2] == f[3] for f in m.faces) == 8
    assert m.poles == {0, 3, 16, 19}  # the four outer corners
    assert m.n_boundaries == 2


def test_dense_counts(examples_dir):
    m = read_compas_json(examples_dir / "dense_quad_mesh_british_museum.json")
    assert (m.n_vertices, m.n_faces, m.n_boundaries) == (342, 295, 2)


@pytest.mark.parametrize(
    "name", ["coarse_quad_mesh_british_museum", "coarse_quad_mesh_british_museum_poles"]
)
def test_every_single_strip_deletion_of_the_coarse_examples(examples_dir, name):
    m = read_compas_json(examples_dir / f"{name}.json")
    assert m.n_strips > 0
    for s in range(m.n_strips):
        d = delete_strips(m, [s])
        assert d.valid, d.reason
        assert d.keeps_topology
        assert d.mesh.n_strips == m.n_strips - 1 - len(d.collateral)


def test_compas2_round_trip_keeps_poles(examples_dir, tmp_path):
    m = read_compas_json(examples_dir / "coarse_quad_mesh_british_museum_poles.json")
    path = write_compas_json(m, tmp_path / "m.json")
    data = json.loads(path.read_text())
    assert data["dtype"] == "compas.datastructures/Mesh"
    assert len(data["data"]["attributes"]["face_pole"]) == 8
    back = read_compas_json(path)
    assert back.poles == m.poles and back.faces == m.faces
    assert (back.vertices == m.vertices).all()
    assert is_isomorphic(back, m)


def test_obj_writer(examples_dir, tmp_path):
    m = read_compas_json(examples_dir / "coarse_quad_mesh_british_museum_poles.json")
    text = write_obj(m, tmp_path / "m.obj").read_text().splitlines()
    assert sum(line.startswith("v ") for line in text) == 20
    faces = [line.split()[1:] for line in text if line.startswith("f ")]
    assert sorted(len(f) for f in faces) == [3] * 8 + [4] * 8
    assert sum(line.startswith("# pole") for line in text) == 4


def test_bad_compas_input_names_the_culprit(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(MeshError, match="bad.json: not valid JSON"):
        read_compas_json(bad)
    data = {
        "vertex": {"0": {"x": 0, "y": 0}, "1": {"x": 1, "y": 0}, "2": {"x": 1, "y": 1}},
        "face": {"7": ["0", "1", "2"]},
        "attributes": {},
    }
    with pytest.raises(MeshError, match="triangle face 0"):
        mesh_from_compas_data(data, "x.json")
    data["face"] = {"7": ["0", "1", "9"]}
    with pytest.raises(MeshError, match="face '7' uses unknown vertex key '9'"):
        mesh_from_compas_data(data, "x.json")
    data["face"] = {"7": ["0", "1", "2"]}
    data["attributes"] = {"face_pole": {"8": 2}}
    with pytest.raises(MeshError, match="face_pole names unknown face '8'"):
        mesh_from_compas_data(data, "x.json")
    with pytest.raises(MeshError, match="vertex '0' has no valid x"):
        mesh_from_compas_data({"vertex": {"0": {"y": 0}}, "face": {}}, "x.json")


def test_compas2_nested_format_is_read():
    # written by hand as COMPAS 2 nests a mesh: its tables under "data", a square and beside it
    # the triangle 1 4 2 whose pole is vertex 4
    xyz = {"0": (0, 0, 0), "1": (1, 0, 0), "2": (1, 1, 0), "3": (0, 1, 0), "4": (2, 0.5, 0.25)}
    data = {
        "dtype": "compas.datastructures/Mesh",
        "data": {
            "attributes": {"face_pole": {"7": 4}},
            "vertex": {k: dict(zip("xyz", v, strict=True)) for k, v in xyz.items()},
            "face": {"3": [0, 1, 2, 3], "7": [1, 4, 2]},
        },
    }
    m = mesh_from_compas_data(data)
    # the triangle becomes the pseudo-quad that ends at its pole doubled
    assert m.faces == ((0, 1, 2, 3), (2, 1, 4, 4)) and m.poles == {4}
    assert m.vertices.tolist() == [list(map(float, v)) for v in xyz.values()]
    # and the writer nests it the same way
    written = mesh_to_compas_data(m)
    assert written["dtype"] == "compas.datastructures/Mesh"
    assert mesh_from_compas_data(written["data"]).faces == m.faces
