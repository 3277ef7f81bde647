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

from grammar_evo.geometry import _metric_kernels as _kernels
from grammar_evo.geometry.areas import face_areas


def face_curvatures(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Curvature ``C_f`` (F,) of every face (0 for triangles)."""
    return _kernels.face_curvatures(*_arrays(xyz, faces))


def corner_angles(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Corner angles in degrees (F, 4) between consecutive edges; NaN in a triangle's unused
    fourth slot."""
    return _kernels.corner_angles(*_arrays(xyz, faces))[0]


def face_skewnesses(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Equiangle skewness ``S_f`` (F,) of every face: against 90° for quads, 60° for
    triangles."""
    return _kernels.corner_angles(*_arrays(xyz, faces))[1]


def _arrays(xyz: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # the kernels' one signature
    return np.ascontiguousarray(xyz, dtype=float), np.ascontiguousarray(faces, dtype=np.int64)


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
