"""Which nodes of a dense mesh are supported: a base set (the boundary curve's corners, the
outer boundary, every boundary loop, or none) and the nodes nearest given plan points.

A support point is the node nearest it in plan, which must lie within a stated tolerance: the
dense vertices move with the design, so a point that no node of a design comes near enough
makes that design invalid (with its reason), never a support somewhere else.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from grammar_evo.evaluators.core import InvalidDesign
from grammar_evo.geometry.dense import DenseMesh

SUPPORT_MODES = ("corners", "boundary", "loops", "points")
"""The base set of supported nodes; ``"points"``: none, only the support points."""
SUPPORT_TOLERANCE = 0.5
"""How far (m) the node nearest a support point may be by default: more than half the
diagonal of a dense face (0.45 to 0.5 m square on the paper's problems at 500 faces)."""


def check_supports(mode: str, points: Sequence[Sequence[float]], tolerance: float) -> None:
    """Raise ValueError unless ``mode`` is one of :data:`SUPPORT_MODES`, ``"points"`` comes
    with at least one point, and the points pass :func:`check_support_points`."""
    if mode not in SUPPORT_MODES:
        raise ValueError(f"supports must be one of {SUPPORT_MODES}, got {mode!r}")
    if mode == "points" and not points:
        raise ValueError("supports = 'points' needs at least one support point")
    check_support_points(points, tolerance)


def check_support_points(points: Sequence[Sequence[float]], tolerance: float) -> None:
    """Raise ValueError unless every point is a finite plan point and ``tolerance`` a
    positive, finite distance."""
    for i, p in enumerate(points):
        if len(p) != 2 or not all(
            isinstance(x, (int, float, np.number)) and not isinstance(x, bool) and math.isfinite(x)
            for x in p
        ):
            raise ValueError(f"support_points[{i}] must be a finite plan point, got {p!r}")
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"support_tolerance must be positive and finite, got {tolerance}")


def point_supports(
    mesh: DenseMesh, points: Sequence[Sequence[float]], tolerance: float
) -> np.ndarray:
    """Return the node nearest each plan point of ``points`` (in their order).

    Raises
    ------
    InvalidDesign
        If a point has no node within ``tolerance``, or two points have the same nearest
        node (the design is too coarse there).
    """
    xy = mesh.vertices[:, :2]
    nodes = []
    for i, p in enumerate(points):
        gaps = np.linalg.norm(xy - np.asarray(p, dtype=float), axis=1)
        v = int(np.argmin(gaps))
        if gaps[v] > tolerance:
            raise InvalidDesign(
                f"support point {i} at ({p[0]:g}, {p[1]:g}) has no node within "
                f"{tolerance:g} (the nearest, {v}, is {gaps[v]:.3g} away)"
            )
        nodes.append(v)
    if len(set(nodes)) < len(nodes):
        raise InvalidDesign(f"two support points have the same nearest node {nodes}")
    return np.array(nodes, dtype=np.int64)


def support_nodes(
    mesh: DenseMesh,
    corners: np.ndarray,
    outer: np.ndarray,
    mode: str,
    points: Sequence[Sequence[float]] = (),
    tolerance: float = math.inf,
) -> np.ndarray:
    """The supported nodes of ``mesh``, sorted: the base set ``mode`` and the nodes of the
    support ``points`` (:func:`point_supports`).

    Parameters
    ----------
    corners : the nodes on the boundary curve's corners; outer : the outer loop's nodes.

    Raises
    ------
    InvalidDesign
        From :func:`point_supports`.
    """
    if mode == "corners":
        base = np.asarray(corners, dtype=np.int64)
    elif mode == "boundary":
        base = np.asarray(outer, dtype=np.int64)
    elif mode == "loops":
        base = np.asarray(mesh.boundary_vertices, dtype=np.int64)
    else:
        base = np.zeros(0, dtype=np.int64)
    return np.union1d(base, point_supports(mesh, points, tolerance)).astype(np.int64)
