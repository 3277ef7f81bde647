"""Panel and edge metrics of dense meshes (Oval et al., sections 3.1.1 and 3.2.1).

Quads (panels ``p0 p1 p2 p3``, diagonals ``d1 = p2 - p0`` and ``d2 = p3 - p1``):

* curvature ``C_f = 2 dL / (L1 + L2)``, with ``L1, L2`` the diagonal lengths and ``dL`` the
  shortest distance between the lines of the two diagonals (0 for a planar quad);
* skewness ``S_f = max((θmax - 90) / 90, (90 - θmin) / 90)`` over the four corner angles in
  degrees (0 for a rectangle).

Triangles (the fans at poles) are always planar: ``C_f = 0``. Their skewness is the same
equiangle skewness measured against the angle of a regular triangle, 60°:
``S_f = max((θmax - 60) / 120, (60 - θmin) / 60)`` — the quad formula is this measure with 90°
(0 for an equilateral triangle, 1 for a degenerate one, like a quad).

Mesh values are area-weighted means ``Σ A_f X_f / Σ A_f``, ``A_f`` the face (vector) area.
The edge-length disparity of a mesh is ``L = (l_max - l_min) / l_tot``.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.geometry.areas import face_areas


def _corners(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    return np.take(np.asarray(xyz, dtype=float), faces.reshape(-1), 0).reshape(-1, 4, 3)


def face_curvatures(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Curvature ``C_f`` (F,) of every face (0 for triangles)."""
    p = _corners(xyz, faces)
    d1, d2 = p[:, 2] - p[:, 0], p[:, 3] - p[:, 1]
    n = np.cross(d1, d2)
    n_len = np.linalg.norm(n, axis=1)
    offset = p[:, 1] - p[:, 0]
    l1, l2 = np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1)
    parallel = n_len <= 1e-12 * l1 * l2
    # parallel diagonals (a degenerate quad): the distance between the parallel lines
    across = np.linalg.norm(np.cross(offset, d1), axis=1) / np.where(l1 > 0, l1, 1.0)
    dl = np.where(
        parallel, across, np.abs(np.sum(offset * n, axis=1)) / np.where(parallel, 1.0, n_len)
    )
    total = l1 + l2
    c = 2.0 * dl / np.where(total > 0, total, 1.0)
    return np.where(faces[:, 2] == faces[:, 3], 0.0, c)


def corner_angles(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Corner angles in degrees (F, 4) between consecutive edges; NaN in a triangle's unused
    fourth slot."""
    p = _corners(xyz, faces)
    tri = faces[:, 2] == faces[:, 3]
    nxt = np.roll(p, -1, axis=1)
    prv = np.roll(p, 1, axis=1)
    # a triangle (a, b, c, c): the corner after c is a, the corner before a is c
    nxt[tri, 2] = p[tri, 0]
    u, v = prv - p, nxt - p
    cross = np.linalg.norm(np.cross(u, v), axis=2)
    angles = np.degrees(np.arctan2(cross, np.sum(u * v, axis=2)))
    angles[tri, 3] = np.nan
    return angles


def face_skewnesses(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Equiangle skewness ``S_f`` (F,) of every face: against 90° for quads, 60° for
    triangles."""
    angles = corner_angles(xyz, faces)
    tri = faces[:, 2] == faces[:, 3]
    ideal = np.where(tri, 60.0, 90.0)
    high = (np.nanmax(angles, axis=1) - ideal) / (180.0 - ideal)
    low = (ideal - np.nanmin(angles, axis=1)) / ideal
    return np.maximum(high, low)


def area_weighted_mean(values: np.ndarray, areas: np.ndarray) -> float:
    """``Σ A_f X_f / Σ A_f``.

    Raises
    ------
    ValueError
        If the total area is not positive.
    """
    total = float(np.sum(areas))
    if not total > 0:
        raise ValueError(f"area-weighted mean needs a positive total area, got {total}")
    return float(np.dot(values, areas) / total)


def panel_metrics(xyz: np.ndarray, faces: np.ndarray) -> dict[str, float]:
    """Area-weighted mean curvature ``C`` and skewness ``S`` of the faces."""
    areas = face_areas(np.asarray(xyz, dtype=float), faces)
    return {
        "C": area_weighted_mean(face_curvatures(xyz, faces), areas),
        "S": area_weighted_mean(face_skewnesses(xyz, faces), areas),
    }


def edge_lengths(xyz: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Lengths (E,) of the edges ``(u, v)``."""
    xyz = np.asarray(xyz, dtype=float)
    d = np.take(xyz, edges[:, 1], 0) - np.take(xyz, edges[:, 0], 0)
    return np.sqrt(np.einsum("ij,ij->i", d, d))


def edge_length_disparity(xyz: np.ndarray, edges: np.ndarray) -> float:
    """``(l_max - l_min) / l_tot`` over the edges.

    Raises
    ------
    ValueError
        If there is no edge or the total length is zero.
    """
    lengths = edge_lengths(xyz, edges)
    total = float(lengths.sum())
    if lengths.size == 0 or not total > 0:
        raise ValueError("edge-length disparity needs edges of positive total length")
    return float((lengths.max() - lengths.min()) / total)
