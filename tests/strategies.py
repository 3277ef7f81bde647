"""Hypothesis strategies: random coarse meshes from grids, pole discs, annuli and deletions."""

from __future__ import annotations

from hypothesis import strategies as st

from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.primitives import annulus, grid, pole_disc
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.meshes import plus_shape


@st.composite
def base_meshes(draw) -> QuadMesh:
    kind = draw(st.sampled_from(["grid", "disc", "annulus", "plus"]))
    if kind == "grid":
        return grid(draw(st.integers(1, 5)), draw(st.integers(1, 5)))
    if kind == "disc":
        return pole_disc(draw(st.integers(3, 7)))
    if kind == "annulus":
        return annulus(draw(st.integers(3, 8)), draw(st.integers(1, 3)))
    return plus_shape()


@st.composite
def meshes(draw, max_deletions: int = 3) -> QuadMesh:
    """A base mesh after a few random valid, topology-keeping strip deletions."""
    mesh = draw(base_meshes())
    for _ in range(draw(st.integers(0, max_deletions))):
        if mesh.n_strips < 3:
            break
        s = draw(st.integers(0, mesh.n_strips - 1))
        d = delete_strips(mesh, [s])
        if d.keeps_topology:
            mesh = d.mesh
    return mesh
