"""A toy problem for fast tests of the search machinery: the plus shape, cheap metrics.

The supermesh is a 3 × 3 grid with its four corner cells removed (a plus sign) refined by one
strip in each arm; every strip is its own group. The evaluator reads counts and lengths off the
coarse mesh (no geometry pipeline), so a whole search takes milliseconds per design.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from grammar_evo.design import DesignSpace
from grammar_evo.mesh import QuadMesh
from grammar_evo.problem import DesignProblem


@dataclass(frozen=True)
class ToyEvaluation:
    metrics: dict[str, float]
    valid: bool = True
    reason: str | None = None
    timings: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ToyEvaluator:
    """Metrics: faces (fewer is better), singularities, and 1 / (total edge length)."""

    reject_faces: int | None = None

    def evaluate(self, mesh: QuadMesh) -> ToyEvaluation:
        if self.reject_faces is not None and mesh.n_faces == self.reject_faces:
            return ToyEvaluation({}, False, f"rejected: {mesh.n_faces} faces")
        xyz = mesh.vertices
        e = np.asarray(mesh.edges)
        length = float(np.linalg.norm(xyz[e[:, 0]] - xyz[e[:, 1]], axis=1).sum())
        return ToyEvaluation(
            {"faces": float(mesh.n_faces), "singular": float(len(mesh.singularities)),
             "inv_length": 1.0 / length}
        )


def cross_cells(arm: int = 2) -> list[tuple[int, int]]:
    """Cells of a plus sign with arms ``arm`` cells long around a centre cell."""
    cells = [(0, 0)]
    for k in range(1, arm + 1):
        cells += [(k, 0), (-k, 0), (0, k), (0, -k)]
    return cells


def plus_mesh(arm: int = 2) -> QuadMesh:
    cells = cross_cells(arm)
    corners = sorted({(x + dx, y + dy) for x, y in cells for dx in (0, 1) for dy in (0, 1)})
    index = {c: i for i, c in enumerate(corners)}
    faces = [(index[(x, y)], index[(x + 1, y)], index[(x + 1, y + 1)], index[(x, y + 1)])
             for x, y in cells]
    return QuadMesh([(x - 0.5, y - 0.5, 0.0) for x, y in corners], faces)


def build_toy(arm: int = 2, reject_faces: int | None = None) -> DesignProblem:
    """Return the toy problem; ``reject_faces`` makes the evaluator reject designs with that
    many faces (to exercise invalid designs)."""
    mesh = plus_mesh(arm)
    space = DesignSpace(mesh, tuple((s,) for s in range(mesh.n_strips)))
    return DesignProblem("toy", space, ToyEvaluator(reject_faces),
                         ("faces", "singular", "inv_length"), {"arm": arm})
