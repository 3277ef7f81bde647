"""A toy problem for fast tests of the search machinery: the plus shape, cheap metrics.

The supermesh is a 3 × 3 grid with its four corner cells removed (a plus sign) refined by one
strip in each arm; every strip is its own group. The evaluator reads counts and lengths off the
coarse mesh (no geometry pipeline), so a whole search takes milliseconds per design.

The plus space holds only 4 designs; ``teeth=k`` builds a comb instead (a row of ``2k - 1``
cells with a tooth on every other one), a bigger space: 10 designs for 3 teeth (9 genes), 22
designs for 4 teeth (12 genes).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.quadmesh import QuadMesh


@dataclass(frozen=True)
class ToyEvaluation:
    metrics: dict[str, float]
    valid: bool = True
    reason: str | None = None
    timings: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ToyEvaluator:
    """Metrics: faces (fewer is better), singularities, and 1 / (total edge length);
    ``delay`` seconds of sleep per evaluation stand in for a costly evaluator."""

    reject_faces: int | None = None
    delay: float = 0.0

    def evaluate(self, mesh: QuadMesh) -> ToyEvaluation:
        if self.delay:
            time.sleep(self.delay)
        if self.reject_faces is not None and mesh.n_faces == self.reject_faces:
            return ToyEvaluation({}, False, f"rejected: {mesh.n_faces} faces")
        xyz = mesh.vertices
        e = np.asarray(mesh.edges)
        length = float(np.linalg.norm(xyz[e[:, 0]] - xyz[e[:, 1]], axis=1).sum())
        return ToyEvaluation(
            {
                "faces": float(mesh.n_faces),
                "singular": float(len(mesh.singularities)),
                "inv_length": 1.0 / length,
            }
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
    faces = [
        (index[(x, y)], index[(x + 1, y)], index[(x + 1, y + 1)], index[(x, y + 1)])
        for x, y in cells
    ]
    return QuadMesh([(x - 0.5, y - 0.5, 0.0) for x, y in corners], faces)


def comb_cells(teeth: int) -> list[tuple[int, int]]:
    """Cells of a comb: a row of ``2 * teeth - 1`` cells, a tooth above every other one."""
    return [(x, 0) for x in range(2 * teeth - 1)] + [(x, 1) for x in range(0, 2 * teeth - 1, 2)]


def cells_mesh(cells: list[tuple[int, int]]) -> QuadMesh:
    """The mesh of unit cells with lower-left corners ``cells``, centred on the origin."""
    corners = sorted({(x + dx, y + dy) for x, y in cells for dx in (0, 1) for dy in (0, 1)})
    index = {c: i for i, c in enumerate(corners)}
    faces = [
        (index[(x, y)], index[(x + 1, y)], index[(x + 1, y + 1)], index[(x, y + 1)])
        for x, y in cells
    ]
    centre = np.mean(corners, axis=0)
    return QuadMesh([(x - centre[0], y - centre[1], 0.0) for x, y in corners], faces)


def build_toy(
    arm: int = 2, reject_faces: int | None = None, teeth: int | None = None, delay: float = 0.0
) -> DesignProblem:
    """Return the toy problem: the plus shape with arms ``arm`` cells long, or a comb of
    ``teeth`` teeth; ``reject_faces`` makes the evaluator reject designs with that many faces
    (to exercise invalid designs); ``delay`` slows each evaluation down by that many seconds
    (to interrupt runs in tests)."""
    if teeth is not None and teeth < 1:
        raise ConfigError(f"toy teeth must be at least 1, got {teeth}")
    mesh = plus_mesh(arm) if teeth is None else cells_mesh(comb_cells(teeth))
    space = DesignSpace(mesh, tuple((s,) for s in range(mesh.n_strips)))
    info = {"arm": arm} if teeth is None else {"teeth": teeth}
    return DesignProblem(
        "toy", space, ToyEvaluator(reject_faces, delay), ("faces", "singular", "inv_length"), info
    )
