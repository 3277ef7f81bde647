"""Reading and writing coarse meshes: COMPAS JSON (legacy and COMPAS 2) and Wavefront OBJ.

Readers check the whole schema: any error is a :class:`~grammar_evo.errors.MeshError` naming
the file and the field (COMPAS key, OBJ line) at fault, never a bare TypeError or
UnicodeDecodeError. Files are UTF-8 (a byte-order mark is allowed).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from grammar_evo.errors import MeshError
from grammar_evo.mesh.quadmesh import QuadMesh

COMPAS_MESH_DTYPE = "compas.datastructures/Mesh"
# a face or vertex an error message names, as the topology checks word them
_FACES = re.compile(r"\bfaces?\s+\(?(\d+(?:(?:,\s*|\s+and\s+)\d+)*)")
_VERTICES = re.compile(r"\bvertex\s+(?:index\s+)?(\d+)")


def _sorted_keys(keys) -> list[str]:
    try:
        return sorted(keys, key=lambda k: int(k))
    except ValueError:
        return sorted(keys)


def _kind(value: Any) -> str:
    """What a JSON value is, in JSON's words, for messages (a scalar with its value)."""
    if value is None or isinstance(value, bool):
        return json.dumps(value)
    if isinstance(value, int | float):
        return f"the number {value}" if len(str(value)) < 40 else "a number"
    if isinstance(value, str):
        return f"the string {value!r}"
    return (
        "a list"
        if isinstance(value, list)
        else ("an object" if isinstance(value, Mapping) else type(value).__name__)
    )


def _located(
    err: MeshError,
    face: Callable[[int], str | None],
    vertex: Callable[[int], str | None],
    numbering: str,
) -> str:
    """The message of a mesh error with where in the file its faces and vertices are."""
    message = str(err)
    notes = []
    for match in _FACES.finditer(message):
        notes += [
            f"face {i} is {face(int(i))}"
            for i in re.findall(r"\d+", match[1])[:4]
            if face(int(i)) is not None
        ]
    notes += [
        f"vertex {i} is {vertex(int(i))}"
        for i in _VERTICES.findall(message)
        if vertex(int(i)) is not None
    ]
    return f"{message} ({'; '.join([*dict.fromkeys(notes), numbering])})"


def _coordinate(attr: Mapping, defaults: Mapping, axis: str, key: str, source: str) -> float:
    value = attr[axis] if axis in attr else defaults.get(axis, 0.0 if axis == "z" else None)
    where = f"{source}: vertex '{key}' has no valid {axis}"
    if value is None and axis not in attr:
        raise MeshError(f"{where}: it has no '{axis}' (attributes {dict(attr)!r})")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MeshError(f"{where}: {axis} is {_kind(value)}, not a number")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        shown = value if isinstance(value, float) else f"an integer of {len(str(value))} digits"
        raise MeshError(f"{where}: {axis} = {shown} is not a finite number")
    return number


def _table(data: Mapping, name: str, what: str, source: str) -> Mapping:
    if name not in data:
        raise MeshError(f"{source}: no '{name}' table in the COMPAS mesh data")
    table = data[name]
    if not isinstance(table, Mapping):
        raise MeshError(
            f"{source}: the '{name}' table must be an object mapping {what}, got {_kind(table)}"
        )
    return table


def _vertex_key(value: Any, where: str) -> str:
    # JSON object keys are strings, face lists hold the keys as integers (or as strings)
    if isinstance(value, bool) or not isinstance(value, int | str):
        raise MeshError(f"{where} {_kind(value)}, not an integer vertex key")
    return str(value)


def mesh_from_compas_data(data: Any, source: str = "<data>") -> QuadMesh:
    """Build a mesh from COMPAS mesh data, legacy flat or COMPAS 2 (``{"dtype", "data"}``).

    Vertex keys are renumbered 0..n-1 in increasing key order; faces keep their key order.
    Triangles need their pole in ``attributes.face_pole``. A missing coordinate is taken from
    ``default_vertex_attributes`` (z defaults to 0).

    Raises
    ------
    MeshError
        If the data is not an object, a table is missing or not an object, a coordinate is not
        a finite number, a face is not a list of vertex keys, or the mesh is invalid; the
        message names ``source`` and the COMPAS key at fault.
    """
    if not isinstance(data, Mapping):
        raise MeshError(f"{source}: COMPAS mesh data must be a JSON object, got {_kind(data)}")
    if isinstance(data.get("data"), Mapping):
        data = data["data"]
    elif "dtype" in data or ("data" in data and "vertex" not in data):
        raise MeshError(
            f"{source}: 'data' must be an object holding the mesh's tables, got "
            f"{_kind(data.get('data'))}"
        )
    vertex = _table(data, "vertex", "vertex keys to {x, y, z}", source)
    face = _table(data, "face", "face keys to lists of vertex keys", source)
    defaults = data.get("default_vertex_attributes") or {}
    if not isinstance(defaults, Mapping):
        raise MeshError(
            f"{source}: 'default_vertex_attributes' must be an object, got {_kind(defaults)}"
        )
    vkeys = _sorted_keys(vertex)
    index = {str(k): i for i, k in enumerate(vkeys)}
    vertices = []
    for k in vkeys:
        attr = vertex[k]
        if not isinstance(attr, Mapping):
            raise MeshError(
                f"{source}: vertex '{k}' has no valid x, y, z: it is {_kind(attr)}, "
                "not an object of coordinates"
            )
        vertices.append(tuple(_coordinate(attr, defaults, a, k, source) for a in "xyz"))
    for name, table in (("vertex", vertex), ("face", face)):
        if not table:
            raise MeshError(f"{source}: the '{name}' table is empty")
    fkeys = _sorted_keys(face)
    faces = []
    for k in fkeys:
        corners = face[k]
        if not isinstance(corners, list):
            raise MeshError(
                f"{source}: face '{k}' must be a list of vertex keys, got {_kind(corners)}"
            )
        row = []
        for v in corners:
            v = _vertex_key(v, f"{source}: face '{k}' has")
            if v not in index:
                raise MeshError(f"{source}: face '{k}' uses unknown vertex key '{v}'")
            row.append(index[v])
        faces.append(row)
    face_index = {str(k): i for i, k in enumerate(fkeys)}
    face_pole = {}
    attributes = data.get("attributes") or {}
    if not isinstance(attributes, Mapping):
        raise MeshError(f"{source}: 'attributes' must be an object, got {_kind(attributes)}")
    poles = attributes.get("face_pole") or {}
    if not isinstance(poles, Mapping):
        raise MeshError(
            f"{source}: attributes 'face_pole' must be an object mapping face keys "
            f"to pole vertex keys, got {_kind(poles)}"
        )
    for fk, pk in poles.items():
        if str(fk) not in face_index:
            raise MeshError(f"{source}: face_pole names unknown face '{fk}'")
        pk = _vertex_key(pk, f"{source}: face_pole of face '{fk}' is")
        if pk not in index:
            raise MeshError(f"{source}: face_pole of face '{fk}' names unknown vertex '{pk}'")
        face_pole[face_index[str(fk)]] = index[pk]
    try:
        return QuadMesh.from_triangles(vertices, faces, face_pole)
    except MeshError as err:
        message = _located(
            err,
            lambda i: f"key '{fkeys[i]}'" if i < len(fkeys) else None,
            lambda i: f"key '{vkeys[i]}'" if i < len(vkeys) else None,
            "faces and vertices are numbered in key order",
        )
        raise MeshError(f"{source}: {message}") from err


def _read_text(path: Path) -> str:
    """The file's text, decoded as UTF-8."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise MeshError(f"{path}: cannot read the mesh file: {err.strerror or err}") from err
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw.count(b"\n", 0, err.start) + 1
        raise MeshError(
            f"{path}: not UTF-8 text: byte {raw[err.start]:#04x} on line {line} "
            f"(offset {err.start}); save the file as UTF-8"
        ) from err


def read_compas_json(path: str | Path) -> QuadMesh:
    """Read a mesh from a COMPAS JSON file (legacy or COMPAS 2).

    Raises
    ------
    MeshError
        If the file cannot be read, is not UTF-8 JSON or not a valid mesh (see
        :func:`mesh_from_compas_data`); the message names the file.

    Examples
    --------
    >>> import tempfile
    >>> path = ge.write_compas_json(ge.pole_disc(5), Path(tempfile.mkdtemp()) / "disc.json")
    >>> disc = ge.read_compas_json(path)
    >>> disc.n_faces, sorted(disc.poles)
    (5, [0])
    """
    path = Path(path)
    text = _read_text(path)
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as err:
        # ValueError: bad syntax, or an integer of more digits than Python converts
        raise MeshError(f"{path}: not valid JSON ({err})") from err
    return mesh_from_compas_data(data, source=str(path))


def mesh_to_compas_data(mesh: QuadMesh, name: str = "Mesh") -> dict[str, Any]:
    """Return COMPAS 2 mesh data; pseudo-quads become triangles with ``face_pole``."""
    vertex = {
        str(i): {"x": float(x), "y": float(y), "z": float(z)}
        for i, (x, y, z) in enumerate(mesh.vertices)
    }
    face = {}
    face_pole = {}
    for i, f in enumerate(mesh.faces):
        if f[2] == f[3]:
            face[str(i)] = [f[0], f[1], f[2]]
            face_pole[str(i)] = f[2]
        else:
            face[str(i)] = list(f)
    return {
        "dtype": COMPAS_MESH_DTYPE,
        "data": {
            "attributes": {"name": name, "face_pole": face_pole},
            "default_vertex_attributes": {"x": 0.0, "y": 0.0, "z": 0.0},
            "default_edge_attributes": {},
            "default_face_attributes": {},
            "vertex": vertex,
            "face": face,
            "facedata": {str(i): {} for i in range(mesh.n_faces)},
            "edgedata": {},
            "max_vertex": mesh.n_vertices - 1,
            "max_face": mesh.n_faces - 1,
        },
    }


def write_compas_json(mesh: QuadMesh, path: str | Path, name: str = "Mesh") -> Path:
    """Write a mesh as COMPAS 2 JSON (pole data kept); return the path.

    Examples
    --------
    >>> import tempfile
    >>> path = ge.write_compas_json(ge.grid(3, 2), Path(tempfile.mkdtemp()) / "grid.json")
    >>> ge.is_isomorphic(ge.read_compas_json(path), ge.grid(3, 2))
    True
    """
    path = Path(path)
    path.write_text(json.dumps(mesh_to_compas_data(mesh, name), indent=1), encoding="utf-8")
    return path


def write_obj(mesh: QuadMesh, path: str | Path) -> Path:
    """Write a mesh as Wavefront OBJ; return the path.

    A pseudo-quad ``(a, b, p, p)`` is written as the triangle ``f a b p``, its pole last, and
    each pole is declared by a ``# pole N`` comment (1-based, as OBJ counts vertices), so that
    :func:`read_obj` reads the same mesh back. Coordinates are written exactly (shortest
    round-trip decimals).

    Examples
    --------
    >>> import tempfile
    >>> path = ge.write_obj(ge.grid(3, 2), Path(tempfile.mkdtemp()) / "grid.obj")
    >>> lines = path.read_text().splitlines()
    >>> sum(line.startswith("v ") for line in lines), sum(line.startswith("f ") for line in lines)
    (12, 6)
    """
    path = Path(path)
    lines = [f"# grammar_evo coarse quad mesh: {mesh.n_vertices} vertices, {mesh.n_faces} faces"]
    lines += [f"# pole {p + 1}" for p in sorted(mesh.poles)]
    lines += ["v " + " ".join(repr(float(c)) for c in xyz) for xyz in mesh.vertices]
    for c in mesh.cycles:
        lines.append("f " + " ".join(str(v + 1) for v in c))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


# statements of no meaning to a coarse mesh's topology and positions
_OBJ_IGNORED = frozenset({"vt", "vn", "vp", "o", "g", "s", "usemtl", "mtllib"})
_POLE_COMMENT = re.compile(r"#\s*pole\s+(\d+)\s*")


def read_obj(path: str | Path) -> QuadMesh:
    """Read a coarse quad mesh from a Wavefront OBJ file, the inverse of :func:`write_obj`.

    ``v`` lines give three coordinates, ``f`` lines four vertices (1-based, or negative:
    relative to the vertices defined so far; ``v/vt/vn`` references keep only the vertex).
    A triangle is a pseudo-quad only if its last vertex is declared a pole by a ``# pole N``
    comment, as :func:`write_obj` writes them. Other comments and ``vt vn vp o g s usemtl
    mtllib`` lines are ignored.

    Raises
    ------
    MeshError
        If the file cannot be read or is not UTF-8, a line is malformed (a ``v`` without three
        finite coordinates, a face of other than 4 vertices or a triangle without a pole, a
        reference out of range, another statement), or the mesh is invalid; the message names
        the file and the line.

    Examples
    --------
    >>> import tempfile
    >>> from grammar_evo.mesh import read_obj
    >>> path = ge.write_obj(ge.pole_disc(5), Path(tempfile.mkdtemp()) / "disc.obj")
    >>> disc = read_obj(path)
    >>> disc.n_faces, sorted(disc.poles), disc.faces == ge.pole_disc(5).faces
    (5, [0], True)
    """
    path = Path(path)
    vertices: list[tuple[float, ...]] = []
    faces: list[tuple[list[int], int]] = []
    poles: dict[int, int] = {}
    for number, line in enumerate(_read_text(path).splitlines(), 1):
        where = f"{path}, line {number}"
        if line.lstrip().startswith("#"):
            match = _POLE_COMMENT.fullmatch(line.strip())
            if match:
                poles.setdefault(int(match[1]) - 1, number)
            continue
        words = line.split("#", 1)[0].split()
        if not words or words[0] in _OBJ_IGNORED:
            continue
        if words[0] == "v":
            vertices.append(_obj_vertex(words[1:], where))
        elif words[0] == "f":
            faces.append(([_obj_reference(w, len(vertices), where) for w in words[1:]], number))
        else:
            raise MeshError(
                f"{where}: unsupported OBJ statement {words[0]!r} (a coarse mesh has v and f lines)"
            )
    return _obj_mesh(path, vertices, faces, poles)


def _obj_vertex(words: list[str], where: str) -> tuple[float, ...]:
    if len(words) != 3:
        raise MeshError(f"{where}: a v line needs 3 coordinates, got {len(words)}")
    try:
        xyz = tuple(float(w) for w in words)
    except ValueError as err:
        raise MeshError(f"{where}: a coordinate of {' '.join(words)!r} is not a number") from err
    if not all(math.isfinite(c) for c in xyz):
        raise MeshError(f"{where}: coordinates {' '.join(words)} are not all finite")
    return xyz


def _obj_reference(word: str, n_defined: int, where: str) -> int:
    """A face corner's 0-based vertex index (range-checked later for positive references,
    which may name vertices defined further on)."""
    try:
        ref = int(word.split("/", 1)[0])
    except ValueError as err:
        raise MeshError(f"{where}: vertex reference {word!r} is not an integer") from err
    if ref == 0:
        raise MeshError(
            f"{where}: vertex reference 0: OBJ counts vertices from 1 (or back from -1)"
        )
    if ref < 0 and n_defined + ref < 0:
        raise MeshError(
            f"{where}: relative vertex reference {ref} goes before the first "
            f"vertex ({n_defined} defined so far)"
        )
    return ref - 1 if ref > 0 else n_defined + ref


def _obj_mesh(
    path: Path, vertices: list, faces: list[tuple[list[int], int]], poles: dict[int, int]
) -> QuadMesh:
    """The mesh of an OBJ file's parsed vertices, faces (with their lines) and poles."""
    n = len(vertices)
    for pole, number in poles.items():
        if not 0 <= pole < n:
            raise MeshError(
                f"{path}, line {number}: pole {pole + 1} is no vertex (the file "
                f"has {n}, numbered from 1)"
            )
    quads = []
    used = set()
    for corners, number in faces:
        where = f"{path}, line {number}"
        for v in corners:
            if v >= n:
                raise MeshError(f"{where}: vertex {v + 1} out of range (the file has {n})")
        if len(corners) == 3 and corners[2] in poles:
            used.add(corners[2])
            corners = [*corners, corners[2]]
        elif len(corners) == 3:
            raise MeshError(
                f"{where}: a triangle; a coarse quad mesh has quads, and "
                "pseudo-quads written as triangles whose last vertex a "
                "'# pole N' comment declares"
            )
        elif len(corners) != 4:
            raise MeshError(
                f"{where}: a face of {len(corners)} vertices; a coarse quad mesh has quads (4)"
            )
        quads.append(corners)
    unused = sorted(set(poles) - used)
    if unused:
        raise MeshError(
            f"{path}, line {poles[unused[0]]}: pole {unused[0] + 1} ends no "
            "triangle (a pole is the last vertex of a pseudo-quad's triangle)"
        )
    try:
        return QuadMesh(vertices, quads)
    except MeshError as err:
        message = _located(
            err,
            lambda i: f"on line {faces[i][1]}" if i < len(faces) else None,
            lambda i: f"OBJ vertex {i + 1}" if i < n else None,
            "faces and vertices are numbered from 0 in file order",
        )
        raise MeshError(f"{path}: {message}") from err
