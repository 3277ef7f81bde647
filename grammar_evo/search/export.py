"""Taking a design of a run to Rhino or COMPAS: its coarse and dense meshes with their final 3D
geometry (the last stage of its evaluation), its metrics as attributes.

The run's problem is rebuilt from the config its store records (for a problem defined by data,
from the same mesh files, checked by their SHA-256), the design's genome decoded and evaluated
again: evaluation is deterministic, and the metrics are checked against the stored ones.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from grammar_evo.config import ProblemConfig
from grammar_evo.design.space import decode, parse_genome
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.io import mesh_to_compas_data
from grammar_evo.search.store import Store, read_table, store_path
from grammar_evo.spec.build import problem_of
from grammar_evo.spec.schema import spec_from_dict

FORMATS = ("compas", "obj")


def stored_problem(run_dir: str | Path):
    """The problem of the run in ``run_dir``, rebuilt from its stored config.

    Raises
    ------
    ConfigError
        If there is no store, or a mesh file of the problem changed or is gone.
    """
    with Store.open(store_path(run_dir), readonly=True) as store:
        info = store.run_info()
    problem = dict(info["config"]["problem"])
    spec = problem.get("spec")
    if spec is not None:
        spec = spec_from_dict(spec)
        for f in (*spec.inputs, *([spec.supermesh] if spec.supermesh else [])):
            try:
                digest = hashlib.sha256(Path(f.path).read_bytes()).hexdigest()
            except OSError as err:
                raise ConfigError(f"the run's mesh file {f.path} cannot be read: {err}") from err
            if digest != f.sha256:
                raise ConfigError(f"the run's mesh file {f.path} changed since the run")
    return problem_of(ProblemConfig(problem["name"], problem.get("params") or {}, spec))


def find_design(run_dir: str | Path, design: str) -> dict:
    """The stored row of ``design``: a design id, a key prefix or a genome string.

    Raises
    ------
    ConfigError
        If the run stores no such design, or several match.
    """
    df = read_table(run_dir, "designs")
    rows = [
        r
        for r in df.to_dict("records")
        if design in (str(r.get("design")), r.get("genome"))
        or (len(design) >= 8 and _hex(r.get("key")).startswith(design))
    ]
    if not rows:
        raise ConfigError(
            f"no design {design!r} in {store_path(run_dir)} (give a design id "
            "from the report, or a genome of 0s and 1s)"
        )
    if len(rows) > 1:
        raise ConfigError(f"{len(rows)} designs match {design!r}: give more of its id")
    return rows[0]


def _hex(key) -> str:
    return key.hex() if isinstance(key, bytes | bytearray) else str(key)


def _polygon_data(vertices: np.ndarray, polygons, name: str, attributes: dict) -> dict:
    """COMPAS 2 mesh data of a polygon mesh."""
    return {
        "dtype": "compas.datastructures/Mesh",
        "data": {
            "attributes": {"name": name, **attributes},
            "default_vertex_attributes": {"x": 0.0, "y": 0.0, "z": 0.0},
            "default_edge_attributes": {},
            "default_face_attributes": {},
            "vertex": {
                str(i): {"x": float(x), "y": float(y), "z": float(z)}
                for i, (x, y, z) in enumerate(vertices)
            },
            "face": {str(i): [int(v) for v in p] for i, p in enumerate(polygons)},
            "facedata": {str(i): {} for i in range(len(polygons))},
            "edgedata": {},
            "max_vertex": len(vertices) - 1,
            "max_face": len(polygons) - 1,
        },
    }


def _obj_text(vertices: np.ndarray, polygons, header: list[str]) -> str:
    lines = [f"# {h}" for h in header]
    lines += ["v " + " ".join(repr(float(c)) for c in xyz) for xyz in vertices]
    lines += ["f " + " ".join(str(int(v) + 1) for v in p) for p in polygons]
    return "\n".join(lines) + "\n"


def export_design(
    run_dir: str | Path, design: str, fmt: str = "compas", out: str | Path | None = None
) -> list[Path]:
    """Write the coarse and the dense mesh of ``design`` into ``out`` (default
    ``run_dir/export``); return the files written.

    Raises
    ------
    ConfigError
        If the format is unknown, the design is not stored or invalid, or its evaluation now
        differs from the stored one.
    """
    if fmt not in FORMATS:
        raise ConfigError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    row = find_design(run_dir, design)
    if not row.get("valid"):
        raise ConfigError(
            f"design {design!r} is invalid ({row.get('reason')}): it has no geometry to export"
        )
    problem = stored_problem(run_dir)
    decoded = decode(problem.space, parse_genome(row["genome"]))
    if not decoded.valid:
        raise ConfigError(f"design {design!r} no longer decodes: {decoded.reason}")
    evaluation = problem.evaluator.evaluate(decoded.mesh)
    if not evaluation.valid:
        raise ConfigError(f"design {design!r} is now invalid: {evaluation.reason}")
    metrics = {k: float(v) for k, v in evaluation.metrics.items()}
    stored = {k: row.get(k) for k in problem.objectives}
    for k, v in stored.items():
        if v is not None and not math.isclose(float(v), metrics[k], rel_tol=1e-6, abs_tol=1e-12):
            raise ConfigError(
                f"design {design!r}: {k} evaluates to {metrics[k]:.6g} now, "
                f"{float(v):.6g} in the store: the evaluator has changed"
            )
    dense = evaluation.dense
    stage = next(reversed(evaluation.geometry)) if evaluation.geometry else "plan"
    coarse = decoded.mesh
    if dense is not None:
        coarse = coarse.with_vertices(np.asarray(dense.vertices)[dense.coarse_vertices])
    ident = str(row.get("design"))
    attributes = {
        "design": ident,
        "genome": row["genome"],
        "problem": problem.name,
        "metrics": metrics,
        "objectives": list(problem.objectives),
        "stage": stage,
    }
    out = Path(out) if out is not None else Path(run_dir) / "export"
    out.mkdir(parents=True, exist_ok=True)
    written = []
    name = f"{problem.name} design {ident}"
    header = [
        f"grammar_evo {name}, genome {row['genome']}",
        *(f"metric {k} = {v!r}" for k, v in metrics.items()),
    ]
    if fmt == "compas":
        data = mesh_to_compas_data(coarse, f"{name} (coarse)")
        data["data"]["attributes"].update(attributes)
        written.append(_write(out / f"{ident}_coarse.json", json.dumps(data, indent=1)))
    else:
        written.append(
            _write(
                out / f"{ident}_coarse.obj",
                _obj_text(coarse.vertices, coarse.cycles, [*header, "coarse"]),
            )
        )
    # an evaluator of one's own may keep no dense geometry: then there is only the coarse mesh
    if dense is not None and fmt == "compas":
        data = _polygon_data(
            dense.vertices, dense.polygons(), f"{name} (dense, {stage})", attributes
        )
        written.append(_write(out / f"{ident}_dense.json", json.dumps(data, indent=1)))
    elif dense is not None:
        written.append(
            _write(
                out / f"{ident}_dense.obj",
                _obj_text(
                    dense.vertices, dense.polygons(), [*header, f"dense, after the {stage} stage"]
                ),
            )
        )
    return written


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


__all__ = ["FORMATS", "export_design", "find_design", "stored_problem"]
