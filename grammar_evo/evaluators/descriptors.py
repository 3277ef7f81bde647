"""Cheap descriptors of a decoded design, known before it is evaluated."""

from __future__ import annotations

from grammar_evo.geometry.densify import strip_density
from grammar_evo.mesh.quadmesh import QuadMesh

FEATURE_NAMES = (
    "vertices",
    "faces",
    "strips",
    "singularities",
    "poles",
    "boundary_vertices",
    "density",
    "dense_faces",
)
"""What a surrogate reads of a decoded coarse mesh beside the genome's bits: its counts, and
the strip density and dense face count its densification will have (zero without a target)."""


def mesh_features(mesh: QuadMesh, target_faces: int | None = None) -> tuple[int, ...]:
    """The :data:`FEATURE_NAMES` of ``mesh``, densified towards ``target_faces`` faces."""
    d = strip_density(mesh, target_faces) if target_faces else 0
    return (
        mesh.n_vertices,
        mesh.n_faces,
        mesh.n_strips,
        len(mesh.singularities),
        len(mesh.poles),
        len(mesh.boundary_vertices),
        d,
        mesh.n_faces * d * d,
    )
