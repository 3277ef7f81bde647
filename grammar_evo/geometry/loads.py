"""Nodal loads of dense meshes: a point load shared among the nodes of the face it falls on.

A vertical point load at plan point ``p`` acts on the face whose plan contains ``p``. Its
share at each corner is the corner's shape function at ``p``: bilinear on a quad (the
parameters ``(s, t)`` of ``p`` found by Newton's method on the quad's bilinear map), linear
on a triangle. The shares are non-negative, add up to 1 and reproduce the point,
``Σ w_i x_i = p``; a load on a node goes to that node alone, one on an edge to its two ends.
Several point loads acting together add up node by node (:func:`nodal_point_loads`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.dense import DenseMesh

_NEWTON_STEPS = 30


def bilinear_parameters(
    corners: np.ndarray, point: np.ndarray, tol: float = 1e-13
) -> np.ndarray | None:
    """Parameters ``(s, t)`` with ``x(s, t) = point`` for the bilinear map of the plan quad
    ``corners`` (4, 2), ``x(s, t) = (1-s)(1-t) c0 + s(1-t) c1 + s t c2 + (1-s) t c3``;
    None if Newton's method does not converge from the centre."""
    c0, c1, c2, c3 = corners
    e, f, g = c1 - c0, c3 - c0, c0 - c1 + c2 - c3
    st = np.array([0.5, 0.5])
    size = float(np.abs(corners - corners.mean(axis=0)).max())
    for _ in range(_NEWTON_STEPS):
        s, t = st
        residual = c0 + s * e + t * f + s * t * g - point
        if np.abs(residual).max() <= tol * size:
            return st
        jacobian = np.column_stack([e + t * g, f + s * g])
        if abs(np.linalg.det(jacobian)) <= 1e-300:
            return None
        st = st - np.linalg.solve(jacobian, residual)
    return None


def bilinear_weights(s: float, t: float) -> np.ndarray:
    """The four bilinear shape functions at ``(s, t)``, corners in the order of
    :func:`bilinear_parameters`."""
    return np.array([(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t])


def point_load_shares(
    mesh: DenseMesh, point: tuple[float, float] | np.ndarray, tol: float = 1e-9
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(nodes, weights)``: the nodes sharing a vertical load at plan ``point`` and
    their shares (adding up to 1), from the first face whose plan contains it.

    Shares below ``tol`` are dropped (the rest renormalised): a point on a node (within
    ``tol`` of the face size in parameters) gives that node alone.

    Raises
    ------
    GeometryError
        If no face's plan contains the point.
    """
    p = np.asarray(point, dtype=float).reshape(2)
    corners = mesh.vertices[mesh.faces, :2]  # (F, 4, 2)
    margin = tol * float(np.ptp(mesh.vertices[:, :2], axis=0).max(initial=1.0))
    inside = np.all(
        (corners.min(axis=1) - margin <= p) & (p <= corners.max(axis=1) + margin), axis=1
    )
    for f in np.flatnonzero(inside):
        if mesh.is_triangle[f]:
            a, b, c = corners[f, :3]
            try:
                lam = np.linalg.solve(np.column_stack([b - a, c - a]), p - a)
            except np.linalg.LinAlgError:
                continue
            weights, nodes = np.array([1 - lam.sum(), lam[0], lam[1]]), mesh.faces[f, :3]
        else:
            st = bilinear_parameters(corners[f], p)
            if st is None:
                continue
            weights, nodes = bilinear_weights(*st), mesh.faces[f]
        if weights.min() < -tol:
            continue
        keep = weights >= tol
        weights = weights[keep] / weights[keep].sum()
        return nodes[keep].astype(np.int64), weights
    raise GeometryError(f"the point load at {p.tolist()} lies on no face of the mesh")


def check_point_loads(loads: Sequence[Sequence[float]]) -> None:
    """Raise ValueError unless every point load is three finite numbers ``(x, y, force)``."""
    for i, load in enumerate(loads):
        if len(load) != 3 or not all(
            isinstance(v, (int, float, np.number)) and not isinstance(v, bool) and math.isfinite(v)
            for v in load
        ):
            raise ValueError(
                f"point_loads[{i}] must be three finite numbers (x, y, force), got {load!r}"
            )


def nodal_point_loads(
    mesh: DenseMesh, loads: Sequence[Sequence[float]]
) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
    """Return the vertical nodal forces (n,) of the point loads ``(x, y, force)`` acting
    together, each shared by :func:`point_load_shares`, with each load's nodes and shares.

    Raises
    ------
    GeometryError
        Naming the load, if no face's plan contains its point.
    """
    forces = np.zeros(mesh.n_vertices)
    nodes, shares = [], []
    for i, (x, y, force) in enumerate(loads):
        try:
            n, w = point_load_shares(mesh, (x, y))
        except GeometryError as err:
            raise GeometryError(f"point load {i}: {err}") from err
        np.add.at(forces, n, force * w)
        nodes.append(n)
        shares.append(w)
    return forces, nodes, shares
