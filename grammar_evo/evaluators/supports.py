"""Which nodes of a frame are supported: the boundary curve's corners, the outer boundary, every
boundary loop (a courtyard's edge too), or the nodes nearest given plan points."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from grammar_evo.evaluators.core import InvalidDesign
from grammar_evo.geometry.dense import DenseMesh

SUPPORT_MODES = ("corners", "boundary", "loops", "points")


def check_supports(mode: str, points: Sequence[Sequence[float]]) -> None:
    """Raise ValueError unless ``mode`` is one of :data:`SUPPORT_MODES` and ``points`` are
    given exactly with ``"points"``."""
    if mode not in SUPPORT_MODES:
        raise ValueError(f"supports must be one of {SUPPORT_MODES}, got {mode!r}")
    if (mode == "points") != bool(points):
        raise ValueError("support_points go with supports = 'points' (at least one)")


def support_nodes(
    mesh: DenseMesh,
    corners: np.ndarray,
    outer: np.ndarray,
    mode: str,
    points: Sequence[Sequence[float]] = (),
) -> np.ndarray:
    """The supported nodes of ``mesh``, sorted.

    Parameters
    ----------
    corners : the nodes on the boundary curve's corners; outer : the outer loop's nodes.

    Raises
    ------
    InvalidDesign
        If two support points have the same nearest node (the design is too coarse there).
    """
    if mode == "corners":
        return np.sort(np.asarray(corners, dtype=np.int64))
    if mode == "boundary":
        return np.sort(np.asarray(outer, dtype=np.int64))
    if mode == "loops":
        return np.asarray(mesh.boundary_vertices, dtype=np.int64)
    xy = mesh.vertices[:, :2]
    nodes = [
        int(np.argmin(np.linalg.norm(xy - np.asarray(p, dtype=float), axis=1))) for p in points
    ]
    if len(set(nodes)) < len(nodes):
        raise InvalidDesign(f"two support points have the same nearest node {nodes}")
    return np.array(sorted(nodes), dtype=np.int64)
