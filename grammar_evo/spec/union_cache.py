"""The chosen supermesh of a problem's inputs, kept on disk: the union of two designs can take
half a minute, and every command that builds the problem (problem, run, enumerate, export)
would compute it again.

An entry is keyed by the SHA-256 of the inputs' bytes, the choice (rule and index) and this
module's format version, so that any change of an input gives a new entry; it holds the
supermesh as COMPAS JSON and the record of the choice. The folder is
``$GRAMMAR_EVO_CACHE`` (``off`` to disable), else ``$XDG_CACHE_HOME/grammar_evo/unions``
(``~/.cache`` by default). A damaged or unreadable entry is ignored (and replaced).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from grammar_evo.errors import MeshError
from grammar_evo.mesh.io import mesh_from_compas_data, mesh_to_compas_data
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.spec.schema import ProblemSpec

VERSION = 1


def cache_dir() -> Path | None:
    """The folder of the entries, or None when caching is off."""
    own = os.environ.get("GRAMMAR_EVO_CACHE")
    if own is not None:
        return None if own.strip().lower() in ("", "off", "0", "no") else Path(own)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "grammar_evo" / "unions"


def entry_path(spec: ProblemSpec) -> Path | None:
    """Where the union of ``spec``'s inputs is kept (None when caching is off)."""
    folder = cache_dir()
    if folder is None:
        return None
    key = json.dumps([VERSION, [f.sha256 for f in spec.inputs], spec.choose, spec.supermesh_index])
    return folder / f"{hashlib.sha256(key.encode()).hexdigest()}.json"


def read_cached_union(spec: ProblemSpec) -> tuple[QuadMesh, dict] | None:
    """The kept supermesh and its record, or None (no entry, caching off, or a damaged one)."""
    path = entry_path(spec)
    if path is None or not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        mesh = mesh_from_compas_data(data["mesh"], str(path))
        info = dict(data["info"])
    except (OSError, ValueError, KeyError, TypeError, MeshError):
        return None
    # the inputs' paths may have moved with the same bytes: record where they are now
    info["inputs"] = [f.path for f in spec.inputs]
    return mesh, info


def write_cached_union(spec: ProblemSpec, mesh: QuadMesh, info: dict) -> None:
    """Keep the supermesh (written whole, then moved in; a cache that cannot be written is
    skipped: it only saves time)."""
    path = entry_path(spec)
    if path is None:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.part")
        partial.write_text(
            json.dumps({"mesh": mesh_to_compas_data(mesh), "info": info}), encoding="utf-8"
        )
        partial.replace(path)
    except OSError:
        return
