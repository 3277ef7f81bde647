"""Coarse quad meshes: the immutable :class:`QuadMesh`, its half-edge topology, strips,
polyedges, isomorphism and canonical keys, primitives, plan embedding and file I/O."""

from grammar_evo.mesh.embedding import embed_on_curve
from grammar_evo.mesh.io import (
    mesh_from_compas_data,
    mesh_to_compas_data,
    read_compas_json,
    read_obj,
    write_compas_json,
    write_obj,
)
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic, isomorphisms, mesh_graph
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.mesh.strips import Strip, StripStructure, find_strips, strip_graph

__all__ = [
    "QuadMesh",
    "Strip",
    "StripStructure",
    "annulus",
    "canonical_key",
    "embed_on_curve",
    "find_strips",
    "grid",
    "is_isomorphic",
    "isomorphisms",
    "mesh_from_compas_data",
    "mesh_graph",
    "mesh_to_compas_data",
    "pole_disc",
    "read_compas_json",
    "read_obj",
    "strip_graph",
    "write_compas_json",
    "write_obj",
]
