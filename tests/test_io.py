"""Mesh files: every schema error of COMPAS JSON and OBJ is a MeshError naming the file and the
field or line; valid meshes round-trip exactly through both formats."""

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.errors import MeshError
from grammar_evo.mesh import read_obj
from grammar_evo.mesh.io import (
    mesh_from_compas_data,
    read_compas_json,
    write_compas_json,
    write_obj,
)
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.mesh.primitives import pole_disc
from tests.strategies import meshes

SQUARE = {
    "0": {"x": 0, "y": 0},
    "1": {"x": 1, "y": 0},
    "2": {"x": 1, "y": 1},
    "3": {"x": 0, "y": 1},
}


def square(**changes) -> dict:
    return {"vertex": SQUARE, "face": {"0": [0, 1, 2, 3]}, **changes}


def test_a_valid_square_reads():
    m = mesh_from_compas_data(square())
    assert m.faces == ((0, 1, 2, 3),) and m.vertices[2].tolist() == [1.0, 1.0, 0.0]


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (3, ["must be a JSON object", "the number 3"]),
        ([1, 2], ["must be a JSON object", "a list"]),
        (None, ["must be a JSON object", "null"]),
        ({"dtype": "compas.datastructures/Mesh", "data": [1]}, ["'data' must be an object"]),
        ({"face": {}}, ["no 'vertex' table"]),
        ({"vertex": SQUARE}, ["no 'face' table"]),
        ({"vertex": [[0, 0, 0]], "face": {}}, ["'vertex' table must be an object", "a list"]),
        (square(face=[[0, 1, 2, 3]]), ["'face' table must be an object", "a list"]),
        ({"vertex": {}, "face": {"0": [0, 1, 2, 3]}}, ["'vertex' table is empty"]),
        (square(face={}), ["'face' table is empty"]),
        ({"vertex": {"0": 7}, "face": {"0": [0]}}, ["vertex '0'", "the number 7"]),
        ({"vertex": {"0": [0, 0, 0]}, "face": {"0": [0]}}, ["vertex '0'", "a list"]),
        (
            {"vertex": {**SQUARE, "1": {"x": "1", "y": 0}}, "face": {}},
            ["vertex '1' has no valid x", "the string '1'"],
        ),
        (
            {"vertex": {**SQUARE, "2": {"x": 1, "y": None}}, "face": {}},
            ["vertex '2' has no valid y", "null"],
        ),
        (
            {"vertex": {**SQUARE, "2": {"x": 1, "y": True}}, "face": {}},
            ["vertex '2' has no valid y", "true"],
        ),
        (
            {"vertex": {**SQUARE, "3": {"x": 0, "y": 1, "z": float("nan")}}, "face": {}},
            ["vertex '3' has no valid z", "not a finite number"],
        ),
        (
            {"vertex": {**SQUARE, "3": {"x": 0, "y": 1e400}}, "face": {}},
            ["vertex '3' has no valid y", "not a finite number"],
        ),
        # a 401-digit integer: float() of it overflows
        (
            {"vertex": {**SQUARE, "0": {"x": 10**400, "y": 0}}, "face": {}},
            ["vertex '0' has no valid x", "401 digits", "not a finite number"],
        ),
        ({"vertex": {**SQUARE, "0": {"y": 0}}, "face": {}}, ["vertex '0' has no valid x"]),
        (square(face={"0": 5}), ["face '0' must be a list", "the number 5"]),
        (square(face={"0": None}), ["face '0' must be a list", "null"]),
        (square(face={"0": {"a": 1}}), ["face '0' must be a list", "an object"]),
        # int(2.7) would be vertex 2: a float is no vertex key
        (square(face={"0": [0, 1, 2.7, 3]}), ["face '0'", "the number 2.7", "not an integer"]),
        (square(face={"0": [0, 1, 2.0, 3]}), ["face '0'", "the number 2.0", "not an integer"]),
        (square(face={"0": [0, 1, None, 3]}), ["face '0'", "null", "not an integer"]),
        (square(face={"0": [0, 1, [2], 3]}), ["face '0'", "a list", "not an integer"]),
        (square(face={"0": [0, 1, True, 3]}), ["face '0'", "true", "not an integer"]),
        (square(face={"0": [0, 1, 2, 9]}), ["face '0' uses unknown vertex key '9'"]),
        (square(attributes=[1]), ["'attributes' must be an object", "a list"]),
        (square(attributes={"face_pole": [1]}), ["'face_pole' must be an object", "a list"]),
        (
            square(attributes={"face_pole": {"0": 2.5}}),
            ["face_pole of face '0'", "the number 2.5", "not an integer"],
        ),
        (square(attributes={"face_pole": {"0": 7}}), ["face_pole of face '0'", "unknown vertex"]),
        (square(default_vertex_attributes=[0]), ["'default_vertex_attributes' must be an object"]),
        # a topology error names the face key as well as its position
        (square(face={"a": [0, 1, 2, 3, 0]}), ["face 0", "has 5 vertices", "face 0 is key 'a'"]),
    ],
)
def test_compas_schema_errors_name_the_field(data, words):
    with pytest.raises(MeshError) as err:
        mesh_from_compas_data(data, "m.json")
    message = str(err.value)
    assert message.startswith("m.json: ")
    for word in words:
        assert word in message


def test_missing_coordinates_come_from_the_defaults():
    data = square(vertex={**SQUARE, "0": {"y": 0}}, default_vertex_attributes={"x": 0.0, "z": 2.0})
    m = mesh_from_compas_data(data)
    assert m.vertices[:, 2].tolist() == [2.0] * 4 and m.vertices[0].tolist() == [0, 0, 2]


def write(tmp_path: Path, name: str, content: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ("{not json", ["not valid JSON"]),
        ("", ["not valid JSON"]),
        ("3", ["must be a JSON object"]),
        # more digits than Python turns into an int: a ValueError that is no JSONDecodeError
        ('{"vertex": {"0": {"x": 1' + "0" * 5000 + ', "y": 0}}}', ["not valid JSON"]),
        ("[" * 100_000 + "]" * 100_000, ["not valid JSON"]),
        ('{"vertex": {"0": {"x": 1e999, "y": 0}}, "face": {}}', ["vertex '0'", "finite"]),
        ('{"vertex": {"0": {"x": NaN, "y": 0}}, "face": {}}', ["vertex '0'", "finite"]),
        (
            '{"attributes": {"name": "Mod\u00e8le"}}'.encode("latin-1"),
            ["not UTF-8", "0xe8", "line 1"],
        ),
        (b"\xff\xfe{}", ["not UTF-8", "0xff"]),
    ],
)
def test_compas_file_errors_name_the_file(tmp_path, content, words):
    path = write(tmp_path, "mesh.json", content)
    with pytest.raises(MeshError) as err:
        read_compas_json(path)
    assert str(err.value).startswith(f"{path}: ")
    for word in words:
        assert word in str(err.value)


def test_a_byte_order_mark_is_allowed(tmp_path):
    path = write(tmp_path, "bom.json", b"\xef\xbb\xbf" + json.dumps(square()).encode())
    assert read_compas_json(path).n_faces == 1


@pytest.mark.parametrize("reader", [read_compas_json, read_obj])
def test_unreadable_files_name_the_path(tmp_path, reader):
    with pytest.raises(
        MeshError, match=f"{tmp_path / 'absent.x'}: cannot read the mesh file: No such file"
    ):
        reader(tmp_path / "absent.x")
    with pytest.raises(MeshError, match="cannot read the mesh file"):
        reader(tmp_path)


# a unit square, then beside its edge 2-3 the triangle 3 2 5 of the pole 5 (1-based)
HAND_OBJ = """\
# a coarse mesh from another program
mtllib mesh.mtl
o patch
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0   # trailing comments are comments
vt 0 0
vt 1 1
vn 0 0 1
g faces
usemtl default
s off
f 1/1/1 2/2/1 3//1 4/1
# pole 5
v 2 0.5 0.25
f -3/1 2/2 -1/1
"""


def test_hand_written_obj_with_texture_normal_and_relative_indices(tmp_path):
    m = read_obj(write(tmp_path, "hand.obj", HAND_OBJ))
    assert m.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0.25]]
    # -1 is vertex 5 (the last defined), -3 vertex 3: the triangle 3 2 5 with its last vertex,
    # the pole, doubled is (3, 2, 5, 5), 0-based (2, 1, 4, 4)
    assert m.faces == ((0, 1, 2, 3), (2, 1, 4, 4))
    assert m.poles == {4}


def test_an_explicit_pseudo_quad_needs_no_pole_comment(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nf 1 2 3 3\n"
    assert read_obj(write(tmp_path, "p.obj", text)).faces == ((0, 1, 2, 2),)


QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


@pytest.mark.parametrize(
    ("content", "words"),
    [
        (QUAD + "f 1 2 3\n", ["line 5", "a triangle", "# pole N"]),
        (QUAD + "v 2 0 0\nf 1 2 5 3 4\n", ["line 6", "a face of 5 vertices"]),
        (QUAD + "f 1 2\n", ["line 5", "a face of 2 vertices"]),
        ("v 0 0\n", ["line 1", "needs 3 coordinates, got 2"]),
        ("v 0 0 0 1\n", ["line 1", "needs 3 coordinates, got 4"]),
        ("v 0 x 0\n", ["line 1", "not a number"]),
        ("v 0 nan 0\n", ["line 1", "not all finite"]),
        ("v 0 1e999 0\n", ["line 1", "not all finite"]),
        (QUAD + "f 1 2 3 a\n", ["line 5", "'a' is not an integer"]),
        (QUAD + "f 1 2 3 2.7\n", ["line 5", "'2.7' is not an integer"]),
        (QUAD + "f 0 1 2 3\n", ["line 5", "reference 0"]),
        (QUAD + "f 1 2 3 9\n", ["line 5", "vertex 9 out of range", "has 4"]),
        (QUAD + "f 1 2 3 5\n", ["line 5", "vertex 5 out of range", "has 4"]),
        (QUAD + "f -1 -2 -3 -5\n", ["line 5", "relative vertex reference -5", "4 defined"]),
        (QUAD + "l 1 2\n", ["line 5", "unsupported OBJ statement 'l'"]),
        ("# pole 9\n" + QUAD + "f 1 2 3 4\n", ["line 1", "pole 9 is no vertex"]),
        ("# pole 1\n" + QUAD + "f 1 2 3 4\n", ["line 1", "pole 1 ends no triangle"]),
        # the triangle's last vertex is not the declared pole
        ("# pole 1\n" + QUAD + "f 1 2 3\n", ["line 6", "a triangle"]),
        # a topology error names the face's line: both faces run along the edge 2 -> 3
        (
            QUAD + "v 2 0 0\nv 2 1 0\nf 1 2 3 4\n\nf 2 3 6 5\n",
            ["inconsistent orientation", "face 1 is on line 9"],
        ),
        ("# Mod\u00e8le\n".encode("latin-1") + QUAD.encode(), ["not UTF-8", "line 1"]),
    ],
)
def test_obj_errors_name_the_file_and_line(tmp_path, content, words):
    path = write(tmp_path, "m.obj", content)
    with pytest.raises(MeshError) as err:
        read_obj(path)
    assert str(err.value).startswith(f"{path}")
    for word in words:
        assert word in str(err.value)


coordinates = st.floats(allow_nan=False, allow_infinity=False, width=64)


@st.composite
def placed_meshes(draw):
    """A random valid mesh at random (finite, any magnitude) positions."""
    mesh = draw(meshes())
    xyz = draw(
        st.lists(
            st.tuples(coordinates, coordinates, coordinates),
            min_size=mesh.n_vertices,
            max_size=mesh.n_vertices,
        )
    )
    return mesh.with_vertices(np.array(xyz, dtype=float).reshape(-1, 3))


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(placed_meshes())
def test_meshes_round_trip_exactly_through_compas_json_and_obj(mesh):
    with tempfile.TemporaryDirectory() as tmp:
        for back in (
            read_compas_json(write_compas_json(mesh, Path(tmp) / "m.json")),
            read_obj(write_obj(mesh, Path(tmp) / "m.obj")),
        ):
            assert back.faces == mesh.faces and back.poles == mesh.poles
            assert np.array_equal(back.vertices, mesh.vertices)
            assert is_isomorphic(back, mesh)


def test_the_obj_writer_declares_each_pole_and_writes_it_last(tmp_path):
    text = write_obj(pole_disc(3), tmp_path / "d.obj").read_text().splitlines()
    assert [line for line in text if line.startswith("# pole")] == ["# pole 1"]
    faces = [line.split()[1:] for line in text if line.startswith("f ")]
    assert faces and all(f[-1] == "1" and len(f) == 3 for f in faces)
