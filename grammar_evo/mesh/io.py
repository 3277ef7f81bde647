"""Reading and writing coarse meshes: COMPAS JSON (legacy and COMPAS 2) and OBJ."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from grammar_evo.errors import MeshError
from grammar_evo.mesh.quadmesh import QuadMesh

COMPAS_MESH_DTYPE = "compas.datastructures/Mesh"


def _sorted_keys(keys) -> list[str]:
    try:
        return sorted(keys, key=lambda k: int(k))
    except ValueError:
        return sorted(keys)


def mesh_from_compas_data(data: Mapping[str, Any], source: str = "<data>") -> QuadMesh:
    """Build a mesh from COMPAS mesh data, legacy flat or COMPAS 2 (``{"dtype", "data"}``).

    Vertex keys are renumbered 0..n-1 in increasing key order; faces keep their key order.
    Triangles need their pole in ``attributes.face_pole``.

    Raises
    ------
    MeshError
        If a key is missing or malformed, or the mesh is invalid; the message names ``source``
        and the COMPAS key at fault.
    """
    if "data" in data and isinstance(data["data"], Mapping):
        data = data["data"]
    for key in ("vertex", "face"):
        if key not in data:
            raise MeshError(f"{source}: no '{key}' table in the COMPAS mesh data")
    vkeys = _sorted_keys(data["vertex"])
    index = {str(k): i for i, k in enumerate(vkeys)}
    vertices = []
    for k in vkeys:
        attr = data["vertex"][k]
        try:
            vertices.append((float(attr["x"]), float(attr["y"]), float(attr.get("z", 0.0))))
        except (KeyError, TypeError, ValueError) as err:
            raise MeshError(f"{source}: vertex '{k}' has no valid x, y: {attr!r}") from err
    fkeys = _sorted_keys(data["face"])
    faces = []
    for k in fkeys:
        try:
            faces.append([index[str(v)] for v in data["face"][k]])
        except KeyError as err:
            raise MeshError(f"{source}: face '{k}' uses unknown vertex key {err}") from err
    attributes = data.get("attributes") or {}
    face_index = {str(k): i for i, k in enumerate(fkeys)}
    face_pole = {}
    for fk, pk in (attributes.get("face_pole") or {}).items():
        if str(fk) not in face_index:
            raise MeshError(f"{source}: face_pole names unknown face '{fk}'")
        if str(pk) not in index:
            raise MeshError(f"{source}: face_pole of face '{fk}' names unknown vertex '{pk}'")
        face_pole[face_index[str(fk)]] = index[str(pk)]
    try:
        return QuadMesh.from_triangles(vertices, faces, face_pole)
    except MeshError as err:
        raise MeshError(
            f"{source}: {err} (indices are positions in key order: vertex keys "
            f"{vkeys[:3]}..., face keys {fkeys[:3]}...)"
        ) from err


def read_compas_json(path: str | Path) -> QuadMesh:
    """Read a mesh from a COMPAS JSON file (legacy or COMPAS 2).

    Raises
    ------
    MeshError
        If the file is not JSON or not a valid mesh; the message names the file.

    Examples
    --------
    >>> import tempfile
    >>> path = ge.write_compas_json(ge.pole_disc(5), Path(tempfile.mkdtemp()) / "disc.json")
    >>> disc = ge.read_compas_json(path)
    >>> disc.n_faces, sorted(disc.poles)
    (5, [0])
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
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
    path.write_text(json.dumps(mesh_to_compas_data(mesh, name), indent=1))
    return path


def write_obj(mesh: QuadMesh, path: str | Path) -> Path:
    """Write a mesh as Wavefront OBJ (pseudo-quads as triangles, poles in comments).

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
    lines += [f"v {x:.12g} {y:.12g} {z:.12g}" for x, y, z in mesh.vertices]
    for c in mesh.cycles:
        lines.append("f " + " ".join(str(v + 1) for v in c))
    path.write_text("\n".join(lines) + "\n")
    return path
