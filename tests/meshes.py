"""Test meshes built by hand, and random relabelling of meshes."""

from __future__ import annotations

import json

import numpy as np

from grammar_evo.mesh.io import mesh_from_compas_data
from grammar_evo.mesh.quadmesh import QuadMesh
from tests.conftest import EXAMPLES


def from_cells(cells) -> QuadMesh:
    """Return the mesh of unit square cells ``(x, y)`` (lower-left corners), unused vertices
    dropped."""
    corners = sorted({(x + dx, y + dy) for x, y in cells for dx in (0, 1) for dy in (0, 1)})
    index = {c: i for i, c in enumerate(corners)}
    faces = [
        (index[(x, y)], index[(x + 1, y)], index[(x + 1, y + 1)], index[(x, y + 1)])
        for x, y in cells
    ]
    return QuadMesh([(x, y, 0.0) for x, y in corners], faces)


def l_shape() -> QuadMesh:
    """Three unit quads in an L: C, E to its right, N above it (the paper's Fig. 8 case).

    Strips by hand: H = (C, E), V = (C, N), the one-face strip of E across its top and
    bottom, the one-face strip of N across its sides: four strips.
    """
    return from_cells([(0, 0), (1, 0), (0, 1)])


def plus_shape() -> QuadMesh:
    """Five unit quads in a plus sign: centre C and arms W, E, S, N (six strips by hand)."""
    return from_cells([(1, 1), (0, 1), (2, 1), (1, 0), (1, 2)])


def relabelled(mesh: QuadMesh, seed: int) -> QuadMesh:
    """Return ``mesh`` with vertices permuted, faces shuffled and rotated at random."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(mesh.n_vertices)
    xyz = np.empty_like(mesh.vertices)
    xyz[perm] = mesh.vertices
    faces = []
    for f in mesh.faces:
        r = int(rng.integers(4))
        g = tuple(int(perm[v]) for v in f)
        faces.append(g[r:] + g[:r])
    order = rng.permutation(len(faces))
    return QuadMesh(xyz, [faces[i] for i in order])


def compas_example(name: str) -> QuadMesh:
    """Load one of the shared COMPAS examples by file stem."""
    return mesh_from_compas_data(json.loads((EXAMPLES / f"{name}.json").read_text()), name)
